// The CPU kernel (threads, timed FFTW plans) against the Reference kernel: same seed, same trajectory to
// round-off. The random numbers are counter-based, so even the stochastic trajectories coincide. The CPU kernel's
// fluid step overlapped with OpenMM's forces gives the same bits as run after them.
#include "../reference/SELMTestSystems.h"
#include <cmath>
#include <cstdlib>
#include <gtest/gtest.h>
#include <map>

using namespace SELM;
using namespace SELM::Test;
using OpenMM::Vec3;

namespace {

const Channel channel{12, 10, 8, 1.0};

struct Trajectory {
    std::vector<Vec3> positions, velocities;
    std::vector<double> u, v, w;
    double overlappedSeconds;  // per step, of the fluid step run beside the forces
};

Trajectory run(const std::string& platformName, double temperature, int threads, const std::string& fluidStepOverlap = "auto",
               bool deterministicTransforms = false, bool ownDrags = false) {
    std::vector<Vec3> centres;
    for (int i = 0; i < 12; i++)
        centres.push_back(Vec3(1.0 + 0.9 * i, 2.0 + 0.55 * (i % 5), 1.5 + 0.4 * (i % 7)));  // overlapping kernels
    auto system = trappedParticles(channel, centres, 3000.0, 400.0);
    auto integrator = waterIntegrator(channel, 0.5, 3e4, temperature);
    integrator->setRandomNumberSeed(12);
    integrator->setFluidStepOverlap(fluidStepOverlap);
    integrator->setDeterministicTransforms(deterministicTransforms);
    for (int i = 0; ownDrags && i < 12; i++)
        integrator->setParticleDrag(i, 3e4 * std::pow(10.0, -(i % 7)));  // six decades
    std::map<std::string, std::string> properties;
    if (platformName == "CPU")
        properties["Threads"] = std::to_string(threads);
    OpenMM::Context context(*system, *integrator, OpenMM::Platform::getPlatformByName(platformName), properties);
    std::vector<Vec3> start = centres, velocities;
    for (std::size_t i = 0; i < start.size(); i++) {
        start[i] += Vec3(0.1 * std::sin(i), 0.1 * std::cos(i), 0.05);
        velocities.push_back(Vec3(0.01 * std::cos(3.0 * i), 0.02, -0.01 * std::sin(i)));
    }
    context.setPositions(start);
    context.setVelocities(velocities);
    integrator->step(100);
    Trajectory t;
    const OpenMM::State state = context.getState(OpenMM::State::Positions | OpenMM::State::Velocities);
    t.positions = state.getPositions();
    t.velocities = state.getVelocities();
    integrator->getFluidVelocity(t.u, t.v, t.w);
    t.overlappedSeconds = integrator->getStepProfile()["overlapped"];
    return t;
}

double relativeDifference(const std::vector<double>& a, const std::vector<double>& b) {
    double diff = 0, scale = 0;
    for (std::size_t i = 0; i < a.size(); i++) {
        diff = std::max(diff, std::abs(a[i] - b[i]));
        scale = std::max(scale, std::abs(b[i]));
    }
    return diff / scale;
}

double relativeDifference(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
    std::vector<double> x, y;
    for (std::size_t i = 0; i < a.size(); i++)
        for (int c = 0; c < 3; c++) {
            x.push_back(a[i][c]);
            y.push_back(b[i][c]);
        }
    return relativeDifference(x, y);
}

void expectAgreement(const Trajectory& cpu, const Trajectory& reference, double tolerance) {
    EXPECT_LT(relativeDifference(cpu.positions, reference.positions), tolerance);
    EXPECT_LT(relativeDifference(cpu.velocities, reference.velocities), tolerance);
    EXPECT_LT(relativeDifference(cpu.u, reference.u), tolerance);
    EXPECT_LT(relativeDifference(cpu.w, reference.w), tolerance);
}

} // namespace

TEST(CpuMatchesReference, DeterministicTrajectoriesAgreeOver100Steps) {
    loadPlugins();
    const Trajectory reference = run("Reference", 0.0, 1);
    for (int threads : {1, 2, 3})
        expectAgreement(run("CPU", 0.0, threads), reference, 1e-8);
}

TEST(CpuMatchesReference, StochasticTrajectoriesWithTheSameSeedAgreeToo) {
    loadPlugins();
    const Trajectory reference = run("Reference", 298.15, 1);
    for (int threads : {1, 2})
        expectAgreement(run("CPU", 298.15, threads), reference, 1e-8);
}

TEST(CpuMatchesReference, EachParticlesOwnDragGivesTheSameTrajectoryOnTwoThreads) {
    // Drags over six decades; one thread is TestSELMParticleDrags'.
    loadPlugins();
    expectAgreement(run("CPU", 298.15, 2, "auto", true, true), run("Reference", 298.15, 1, "auto", true, true), 1e-8);
}

TEST(CpuMatchesReference, CpuRunsAreBitIdenticalForTheSameSeedAndThreads) {
    loadPlugins();
    const Trajectory a = run("CPU", 298.15, 2), b = run("CPU", 298.15, 2);
    EXPECT_EQ(a.positions, b.positions);
    EXPECT_EQ(a.u, b.u);
}

TEST(CpuMatchesReference, OverlappingTheFluidStepWithTheForcesChangesNoBit) {
    // On two threads the CPU kernel can run each step's fluid step while OpenMM computes the next step's forces.
    // "always": the forces of this small System are too quick for "auto" to do it; deterministic plans: the same
    // plans for both runs, whatever timing would choose.
    loadPlugins();
    const Trajectory overlapped = run("CPU", 298.15, 2, "always", true);
    const Trajectory sequential = run("CPU", 298.15, 2, "never", true);
    EXPECT_GT(overlapped.overlappedSeconds, 0.0);
    EXPECT_EQ(sequential.overlappedSeconds, 0.0);
    EXPECT_EQ(overlapped.positions, sequential.positions);
    EXPECT_EQ(overlapped.velocities, sequential.velocities);
    EXPECT_EQ(overlapped.u, sequential.u);
    EXPECT_EQ(overlapped.v, sequential.v);
    EXPECT_EQ(overlapped.w, sequential.w);
}
