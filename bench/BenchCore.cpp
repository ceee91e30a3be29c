// Google Benchmark of the core's pieces on the paper's 60 x 30 x 20 channel (Sec. 5.5), with 3150 beads for
// the coupling: random numbers, thermal forcing, Crank-Nicolson Stokes step, projection and its FFTs alone,
// interpolation and spreading (each alone and together, of independent beads and of trimers), one product with W
// as the exchange forms it (SlipResponseProduct), and whole steps. Threads: the benchmark argument; FFTW plans:
// measured. The design choices' benchmarks (bench/results/design_choices.md): xy transforms and their planning time
// by planning kind, interpolation and spreading on vectors in column order, the fluid-only step with its fluid step
// always in the background, and a loop's hand-off on the core's team against OpenMM's ThreadPool.
//   build/bench/BenchCore --benchmark_min_time=0.5
#include "RandomTrimers.h"
#include "selm/HostChannelDynamics.h"
#include "selm/SpectralThermalForcing.h"
#include <atomic>
#include <benchmark/benchmark.h>
#include <chrono>
#include <cstdlib>
#include <fftw3.h>
#include <openmm/internal/ThreadPool.h>
#include <pthread.h>
#include <random>
#include <thread>

using namespace SELM;
using OpenMM::Vec3;

namespace {

ChannelParameters denseChannel() {
    ChannelParameters p;
    p.grid = ChannelGrid(60, 30, 20, 1.0);
    p.timeStep = 0.1;
    p.drag = 5.676e4;
    return p;
}

std::vector<Vec3> randomBeads(int n) {
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> uniform(0, 1);
    std::vector<Vec3> x(n);
    for (Vec3& r : x)
        r = Vec3(60 * uniform(rng), 30 * uniform(rng), 1 + 18 * uniform(rng));
    return x;
}

Execution execution(const benchmark::State& state) {
    Execution e;
    e.threads = (int) state.range(0);
    e.planning = ChannelTransforms::Planning::Measured;
    return e;
}

void RandomNormals(benchmark::State& state) {
    RandomStream random(1);
    std::vector<double> x(1 << 20);
    std::uint64_t step = 0;
    for (auto _ : state)
        random.fillNormals(step++, 0, x.size(), x.data());
    state.SetItemsProcessed(state.iterations() * x.size());
}

void ThermalForcingInModeSpace(benchmark::State& state) {
    const ChannelParameters p = denseChannel();
    ChannelTransforms transforms(p.grid, ChannelTransforms::Planning::Measured);
    SpectralThermalForcing forcing(transforms);
    std::vector<double> normals(forcing.numNormals());
    RandomStream(1).fillNormals(0, 0, normals.size(), normals.data());
    SpectralArray spectra[3];
    for (int c = 0; c < 3; c++)
        spectra[c] = transforms.makeSpectrum(p.grid.columnLength(c));
    for (auto _ : state)
        forcing.addModes(normals.data(), 1.0, spectra);
}

void CrankNicolsonFluidStep(benchmark::State& state) {
    const ChannelParameters p = denseChannel();
    Execution e;
    e.threads = (int) state.range(0);
    e.planning = ChannelTransforms::Planning::Measured;
    const CoupledParticles none(std::vector<double>{});
    HostStepBackend backend(p, none, e);
    backend.configure(p);
    CrankNicolsonStokesFluid fluid(p);
    for (auto _ : state)
        fluid.advance(backend, 0.0);
}

void Projection(benchmark::State& state) {
    const ChannelParameters p = denseChannel();
    Parallel parallel((int) state.range(0));
    ChannelTransforms transforms(p.grid, ChannelTransforms::Planning::Measured, parallel);
    PressureProjection projection(transforms, parallel);
    FaceField u(p.grid);
    for (auto _ : state)
        projection.project(u);
}

// The FFTs of one projection alone (the divergence's forward xy transform, the pressure's inverse): its floor.
void ProjectionTransforms(benchmark::State& state) {
    const ChannelParameters p = denseChannel();
    Parallel parallel((int) state.range(0));
    ChannelTransforms transforms(p.grid, ChannelTransforms::Planning::Measured, parallel);
    CellField pressure(p.grid.numCells());
    SpectralArray spectrum = transforms.makeSpectrum(p.grid.nz);
    for (auto _ : state) {
        transforms.forwardXY(p.grid.nz, pressure.data(), spectrum.data());
        transforms.inverseXY(p.grid.nz, spectrum.data(), pressure.data());
    }
}

// Interpolation and spreading of these beads on the dense channel's grid; pass: what one iteration does.
template <class Pass>
void Coupling(benchmark::State& state, const std::vector<Vec3>& beads, const Pass& pass) {
    const ChannelParameters p = denseChannel();
    Parallel parallel((int) state.range(0));
    KernelCoupling coupling(p.grid, PeskinKernel(), parallel);
    coupling.locate(beads);
    FaceField u(p.grid);
    std::vector<Vec3> v(beads.size(), Vec3(1, 2, 3));
    for (auto _ : state)
        pass(coupling, u, v);
}

void InterpolateAndSpread(benchmark::State& state, const std::vector<Vec3>& beads) {
    Coupling(state, beads, [](const KernelCoupling& c, FaceField& u, std::vector<Vec3>& v) {
        c.interpolate(u, v);
        c.spread(v, u);
    });
}

void InterpolateBeads(benchmark::State& state) {
    Coupling(state, randomBeads(3150), [](const KernelCoupling& c, FaceField& u, std::vector<Vec3>& v) { c.interpolate(u, v); });
}

void SpreadBeads(benchmark::State& state) {
    Coupling(state, randomBeads(3150), [](const KernelCoupling& c, FaceField& u, std::vector<Vec3>& v) { c.spread(v, u); });
}

// One product with W as the exchange's conjugate gradients form it: spread (overwriting), project, interpolate,
// on vectors in column order.
void SlipResponseProduct(benchmark::State& state) {
    const ChannelParameters p = denseChannel();
    Parallel parallel((int) state.range(0));
    ChannelTransforms transforms(p.grid, ChannelTransforms::Planning::Measured, parallel);
    PressureProjection projection(transforms, parallel);
    KernelCoupling coupling(p.grid, PeskinKernel(), parallel);
    coupling.locate(randomTrimers(1050));
    SlipResponse response(coupling, projection, p.fluidDensity);
    const std::vector<double> inverseMass(3150, 1.0 / 19200.0);
    std::vector<Vec3> q(3150, Vec3(1, 2, 3)), out;
    FaceField share(p.grid);
    for (auto _ : state) {
        response.applyInColumnOrder(inverseMass, q, out, share);
        std::swap(q, out);
    }
}

void InterpolateAndSpreadBeads(benchmark::State& state) { InterpolateAndSpread(state, randomBeads(3150)); }

// The same pair on vectors in the coupling's column order, as the exchange's conjugate gradients keep them.
void InterpolateAndSpreadBeadsInColumnOrder(benchmark::State& state) {
    Coupling(state, randomBeads(3150), [](const KernelCoupling& c, FaceField& u, std::vector<Vec3>& v) {
        c.interpolateInColumnOrder(u, v);
        c.spreadInColumnOrder(v, u);
    });
}

// A forward and an inverse xy transform of the u columns, serial, with plans of the given kind (0 deterministic,
// 1 measured, 2 patient), planned afresh: the counter "planning s" is the seconds the plans took without wisdom.
void XYTransforms(benchmark::State& state) {
    const ChannelParameters p = denseChannel();
    const ChannelTransforms::Planning kinds[] = {ChannelTransforms::Planning::Deterministic, ChannelTransforms::Planning::Measured,
                                                 ChannelTransforms::Planning::Patient};
    fftw_forget_wisdom();
    const auto began = std::chrono::steady_clock::now();
    ChannelTransforms transforms(p.grid, kinds[state.range(0)]);
    state.counters["planning s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
    FaceField u(p.grid);
    SpectralArray spectrum = transforms.makeSpectrum(p.grid.nz);
    for (auto _ : state) {
        transforms.forwardXY(p.grid.nz, u[0].data(), spectrum.data());
        transforms.inverseXY(p.grid.nz, spectrum.data(), u[0].data());
    }
}

// One empty parallel loop over the team's members: the cost of handing a loop over and waiting for it.
void TeamHandOff(benchmark::State& state) {
    Parallel parallel((int) state.range(0));
    for (auto _ : state)
        parallel.forRange((std::size_t) state.range(0), [](std::size_t, std::size_t, int) {});
}

// The same through OpenMM's ThreadPool (a condition variable per hand-off).
void ThreadPoolHandOff(benchmark::State& state) {
    OpenMM::ThreadPool pool((int) state.range(0));
    for (auto _ : state) {
        pool.execute([](OpenMM::ThreadPool&, int) {});
        pool.waitForThreads();
    }
}
// The host's cost of moving a cache line between its two CPUs and back (a flag passed between threads pinned to CPUs
// 0 and 1): the price of each transpose in a team's product. On the shared test machine it changes with the host's
// placement of the vCPUs, and the products' two-thread times change with it.
void CoreRoundTrip(benchmark::State& state) {
    alignas(64) static std::atomic<long> flag;
    const auto pin = [](int cpu) {
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET(cpu, &set);
        return pthread_setaffinity_np(pthread_self(), sizeof set, &set) == 0;
    };
    const long trips = 100000;
    cpu_set_t callers;
    // Two threads spinning on one CPU would wait a scheduler slice per trip: run only where CPUs 0 and 1 are both ours.
    if (pthread_getaffinity_np(pthread_self(), sizeof callers, &callers) != 0 || !CPU_ISSET(0, &callers) || !CPU_ISSET(1, &callers)) {
        state.SkipWithError("CPUs 0 and 1 are not both available to this process");
        return;
    }
    for (auto _ : state) {
        flag = 0;
        std::thread echo([&] {
            if (!pin(1))
                std::abort();  // checked above: CPU 1 is in the caller's set
            for (long i = 0; i < trips; i++) {
                while (flag.load(std::memory_order_acquire) != 2 * i + 1) {
                }
                flag.store(2 * i + 2, std::memory_order_release);
            }
        });
        if (!pin(0))
            std::abort();
        const auto start = std::chrono::steady_clock::now();
        for (long i = 0; i < trips; i++) {
            flag.store(2 * i + 1, std::memory_order_release);
            while (flag.load(std::memory_order_acquire) != 2 * i + 2) {
            }
        }
        state.SetIterationTime(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() / trips);
        echo.join();
    }
    pthread_setaffinity_np(pthread_self(), sizeof callers, &callers);  // the benchmarks after this one run unpinned
}

void InterpolateAndSpreadTrimers(benchmark::State& state) { InterpolateAndSpread(state, randomTrimers(1050)); }

void Step(benchmark::State& state, int beads, double temperature) {
    ChannelParameters p = denseChannel();
    p.temperature = temperature;
    HostChannelDynamics dynamics(p, std::vector<double>(beads, 19200.0), 1, execution(state));
    std::vector<Vec3> x = randomBeads(beads), v(beads), f(beads);
    int iterations = 0;
    for (auto _ : state) {
        dynamics.step(x, v, f);
        iterations += dynamics.lastExchangeIterations();
    }
    state.counters["CG iterations"] = benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
}

void FluidOnlyStep(benchmark::State& state) { Step(state, 0, 298.15); }
// With the fluid step always left in the background (FluidOverlap::Always) and nothing to overlap it with: what the
// hand-overs cost when OpenMM's forces take no time.
void FluidOnlyStepOverlapped(benchmark::State& state) {
    Execution e = execution(state);
    e.fluidOverlap = FluidOverlap::Always;
    HostChannelDynamics dynamics(denseChannel(), {}, 1, e);
    std::vector<Vec3> x, v, f;
    for (auto _ : state)
        dynamics.step(x, v, f);
    dynamics.finishFluidStep();
}
void DenseStep(benchmark::State& state) { Step(state, 3150, 298.15); }
void DenseStepAtZeroTemperature(benchmark::State& state) { Step(state, 3150, 0.0); }

} // namespace

BENCHMARK(RandomNormals)->Unit(benchmark::kMillisecond);
BENCHMARK(ThermalForcingInModeSpace)->Unit(benchmark::kMillisecond);
BENCHMARK(CrankNicolsonFluidStep)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(Projection)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(ProjectionTransforms)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(InterpolateBeads)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(SpreadBeads)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(InterpolateAndSpreadBeads)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(InterpolateAndSpreadBeadsInColumnOrder)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(XYTransforms)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);
BENCHMARK(TeamHandOff)->Arg(2)->Unit(benchmark::kMicrosecond);
BENCHMARK(ThreadPoolHandOff)->Arg(2)->Unit(benchmark::kMicrosecond);
BENCHMARK(SlipResponseProduct)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(CoreRoundTrip)->UseManualTime()->Iterations(10)->Unit(benchmark::kNanosecond);
BENCHMARK(InterpolateAndSpreadTrimers)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(FluidOnlyStep)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(FluidOnlyStepOverlapped)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(DenseStep)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(DenseStepAtZeroTemperature)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
