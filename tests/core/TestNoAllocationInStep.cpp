// The plugin allocates nothing inside a step (issue 4): every buffer and FFTW plan is made when the dynamics is
// built. The heap functions are interposed in this executable (its definitions win over libc's for every library,
// FFTW's and libstdc++'s operator new included) and count the calls made while steps run, by the library that
// called: FFTW's DST and some of its multi-dimensional algorithms allocate a scratch buffer inside every execution of a plan (FFTW's own
// design, reported but not counted against the plugin); anything else is the plugin's (or the C++ library's on
// its behalf) and must be zero.
#include "selm/HostChannelDynamics.h"
#include <atomic>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <dlfcn.h>
#include <fftw3.h>
#include <cmath>
#include <gtest/gtest.h>
#include <random>

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
}

namespace {
std::atomic<bool> counting{false};
std::atomic<long> allocations{0}, fftwAllocations{0};
// caller: the return address of the interposed function, i.e. the code that asked for memory.
thread_local bool noting = false;  // dladdr may allocate itself
__attribute__((noinline)) void note(void* caller) {
    if (!counting.load(std::memory_order_relaxed) || noting)
        return;
    noting = true;
    Dl_info info;
    const bool fftw = dladdr(caller, &info) != 0 && info.dli_fname != nullptr && std::strstr(info.dli_fname, "libfftw3") != nullptr;
    (fftw ? fftwAllocations : allocations).fetch_add(1, std::memory_order_relaxed);
    noting = false;
}
} // namespace

extern "C" {
void* malloc(std::size_t n) {
    note(__builtin_return_address(0));
    return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) {
    note(__builtin_return_address(0));
    return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) {
    note(__builtin_return_address(0));
    return __libc_realloc(p, n);
}
void* memalign(std::size_t alignment, std::size_t n) {
    note(__builtin_return_address(0));
    return __libc_memalign(alignment, n);
}
void* aligned_alloc(std::size_t alignment, std::size_t n) {
    note(__builtin_return_address(0));
    return __libc_memalign(alignment, n);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t n) {
    note(__builtin_return_address(0));
    *out = __libc_memalign(alignment, n);
    return *out != nullptr ? 0 : 12;  // ENOMEM
}
}

using namespace SELM;
using OpenMM::Vec3;

namespace {

struct Case {
    const char* name;
    ChannelGrid grid;
    int beads, threads;
    FluidSchemeType fluid;
    ExchangeSchemeType exchange;
    ThermalForcingType forcing;
    bool overlapFluid = false;
    bool ownDrags = false;  // each bead its own drag (over three decades)
};

// The plugin's allocations over `steps` steps; FFTW's are printed.
long allocationsPerSteps(const Case& c, int steps) {
    ChannelParameters p;
    p.grid = c.grid;
    p.timeStep = (c.fluid == FluidSchemeType::EulerMaruyama ? 0.01 : 0.1);
    p.drag = (c.exchange == ExchangeSchemeType::Explicit ? 2000.0 : 5.676e4);
    p.fluidScheme = c.fluid;
    p.exchangeScheme = c.exchange;
    p.thermalForcing = c.forcing;
    for (int i = 0; c.ownDrags && i < c.beads; i++)
        p.particleDrags.push_back(p.drag * std::pow(10.0, -(i % 4)));
    Execution e;
    e.threads = c.threads;
    e.planning = ChannelTransforms::Planning::Patient;  // the CPU kernel's
    e.fluidOverlap = (c.overlapFluid ? FluidOverlap::Always : FluidOverlap::Never);
    HostChannelDynamics dynamics(p, std::vector<double>(c.beads, 19200.0), 7, e);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> uniform(0, 1);
    std::vector<Vec3> x(c.beads), v(c.beads), f(c.beads);
    const ChannelGrid& g = c.grid;
    for (Vec3& r : x)
        r = Vec3(g.nx * g.h * uniform(rng), g.ny * g.h * uniform(rng), g.h + (g.nz - 2) * g.h * uniform(rng));
    for (int s = 0; s < 2; s++)  // the first steps may size what depends on the particles
        dynamics.step(x, v, f);
    allocations = 0;
    fftwAllocations = 0;
    counting = true;
    for (int s = 0; s < steps; s++)
        dynamics.step(x, v, f);
    dynamics.finishFluidStep();
    counting = false;
    std::printf("%-45s FFTW's scratch buffers per step: %.0f\n", c.name, (double) fftwAllocations.load() / steps);
    return allocations.load();
}

} // namespace

std::vector<double>* volatile escape = nullptr;
FaceField* volatile escapeField = nullptr;

TEST(NoAllocationInStep, TheInterposedHeapSeesAllocations) {
    // The counter works: a new vector allocates twice (the object and its storage), a FaceField's aligned arrays
    // once per component, and a DCT-II plan of FFTW allocates its scratch inside the execution.
    double column[20] = {};
    fftw_plan dct = fftw_plan_r2r_1d(20, column, column, FFTW_REDFT10, FFTW_ESTIMATE);
    allocations = 0;
    fftwAllocations = 0;
    counting = true;
    std::vector<double>* probe = new std::vector<double>(100);
    FaceField* field = new FaceField(ChannelGrid(4, 4, 4, 1.0));
    escape = probe;  // the allocations may not be elided
    escapeField = field;
    fftw_execute(dct);
    counting = false;
    EXPECT_EQ(allocations.load(), 2 + 1 + 3);
    EXPECT_GE(fftwAllocations.load(), 1);
    fftw_destroy_plan(dct);
    delete field;
    delete probe;
}

TEST(NoAllocationInStep, NoSchemeAllocatesInsideAStep) {
    const ChannelGrid paper(60, 30, 20, 1.0), small(20, 12, 10, 1.0);
    const Case cases[] = {
        {"defaults, the dense scene's grid and beads", paper, 3150, 1, FluidSchemeType::CrankNicolsonStokes, ExchangeSchemeType::Midpoint, ThermalForcingType::Spectral},
        {"defaults, 2 threads", small, 200, 2, FluidSchemeType::CrankNicolsonStokes, ExchangeSchemeType::Midpoint, ThermalForcingType::Spectral},
        {"defaults, 2 threads, fluid step in the background", small, 200, 2, FluidSchemeType::CrankNicolsonStokes, ExchangeSchemeType::Midpoint,
         ThermalForcingType::Spectral, true},
        {"stochastic-stress", small, 200, 1, FluidSchemeType::CrankNicolsonStokes, ExchangeSchemeType::Midpoint, ThermalForcingType::StochasticStress},
        {"backward-euler", small, 200, 1, FluidSchemeType::CrankNicolsonStokes, ExchangeSchemeType::BackwardEuler, ThermalForcingType::Spectral},
        {"euler-maruyama + explicit", small, 200, 1, FluidSchemeType::EulerMaruyama, ExchangeSchemeType::Explicit, ThermalForcingType::Spectral},
        {"steady-stokes", small, 200, 1, FluidSchemeType::SteadyStokes, ExchangeSchemeType::Midpoint, ThermalForcingType::Spectral},
        {"each particle's own drag, 2 threads", small, 200, 2, FluidSchemeType::CrankNicolsonStokes, ExchangeSchemeType::Midpoint,
         ThermalForcingType::Spectral, false, true},
        {"each particle's own drag, backward-euler", small, 200, 1, FluidSchemeType::CrankNicolsonStokes, ExchangeSchemeType::BackwardEuler,
         ThermalForcingType::Spectral, false, true},
        {"each particle's own drag, explicit", small, 200, 1, FluidSchemeType::EulerMaruyama, ExchangeSchemeType::Explicit, ThermalForcingType::Spectral,
         false, true},
    };
    for (const Case& c : cases)
        EXPECT_EQ(allocationsPerSteps(c, 3), 0) << c.name;
}
