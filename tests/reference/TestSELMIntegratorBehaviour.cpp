// Reproducibility, checkpoints, fixed particles and parameter changes, through OpenMM, on every platform.
#include "SELMTestSystems.h"
#include <gtest/gtest.h>
#include <sstream>

using namespace SELM;
using namespace SELM::Test;
using OpenMM::Vec3;

namespace {

const Channel channel{8, 8, 6, 1.0};
const std::vector<Vec3> centres = {Vec3(2.1, 3.2, 2.5), Vec3(2.8, 3.6, 3.1), Vec3(6.0, 6.1, 1.2)};

struct Snapshot {
    std::vector<Vec3> positions, velocities;
    std::vector<double> u, v, w;
    bool operator==(const Snapshot& o) const { return positions == o.positions && velocities == o.velocities && u == o.u && v == o.v && w == o.w; }
};

Snapshot snapshot(OpenMM::Context& context, SELMChannelIntegrator& integrator) {
    Snapshot s;
    const OpenMM::State state = context.getState(OpenMM::State::Positions | OpenMM::State::Velocities);
    s.positions = state.getPositions();
    s.velocities = state.getVelocities();
    integrator.getFluidVelocity(s.u, s.v, s.w);
    return s;
}

struct Simulation {
    std::unique_ptr<OpenMM::System> system;
    std::unique_ptr<SELMChannelIntegrator> integrator;
    std::unique_ptr<OpenMM::Context> context;
    Simulation(const std::string& platform, int seed, std::vector<double> masses = {}, double temperature = 298.15) {
        system = trappedParticles(channel, centres, 2000.0, 300.0);
        for (std::size_t i = 0; i < masses.size(); i++)
            system->setParticleMass(i, masses[i]);
        integrator = waterIntegrator(channel, 0.5, 2e4, temperature);
        integrator->setRandomNumberSeed(seed);
        context = std::make_unique<OpenMM::Context>(*system, *integrator, OpenMM::Platform::getPlatformByName(platform));
        context->setPositions(centres);
    }
};

class Behaviour : public ::testing::TestWithParam<std::string> {
protected:
    void SetUp() override { loadPlugins(); }
};

} // namespace

TEST_P(Behaviour, SameSeedGivesTheSameTrajectoryBitForBit) {
    Simulation a(GetParam(), 17), b(GetParam(), 17), c(GetParam(), 18);
    a.integrator->step(25);
    b.integrator->step(25);
    c.integrator->step(25);
    EXPECT_TRUE(snapshot(*a.context, *a.integrator) == snapshot(*b.context, *b.integrator));
    EXPECT_FALSE(snapshot(*a.context, *a.integrator) == snapshot(*c.context, *c.integrator));
}

TEST_P(Behaviour, CheckpointContinuationReproducesTheUninterruptedRun) {
    Simulation uninterrupted(GetParam(), 23), first(GetParam(), 23);
    uninterrupted.integrator->step(40);
    first.integrator->step(15);
    std::stringstream checkpoint;
    first.context->createCheckpoint(checkpoint);
    first.integrator->step(7);  // moves on; the checkpoint must restore the fluid and the random state
    // A fresh context with a different seed: everything must come from the checkpoint.
    Simulation resumed(GetParam(), 99);
    resumed.context->loadCheckpoint(checkpoint);
    resumed.integrator->step(25);
    EXPECT_TRUE(snapshot(*uninterrupted.context, *uninterrupted.integrator) == snapshot(*resumed.context, *resumed.integrator));
    EXPECT_EQ(resumed.context->getState(0).getStepCount(), 40);
}

TEST_P(Behaviour, MassZeroParticleIsFixedAndUncoupled) {
    // Particle 2 fixed: it does not move, and (not being coupled) it changes nothing for the others,
    // whatever its position, even outside the channel.
    Simulation withFixed(GetParam(), 31, {2000.0, 2000.0, 0.0});
    std::vector<Vec3> elsewhere = centres;
    elsewhere[2] = Vec3(1.0, 1.0, -3.0);
    Simulation movedFixed(GetParam(), 31, {2000.0, 2000.0, 0.0});
    movedFixed.context->setPositions(elsewhere);
    withFixed.integrator->step(20);
    movedFixed.integrator->step(20);
    const Snapshot s = snapshot(*withFixed.context, *withFixed.integrator), t = snapshot(*movedFixed.context, *movedFixed.integrator);
    EXPECT_EQ(s.positions[2], centres[2]);
    EXPECT_EQ(s.velocities[2], Vec3());
    EXPECT_EQ(s.u, t.u);
    EXPECT_EQ(s.positions[0], t.positions[0]);
}

TEST_P(Behaviour, ZeroTemperatureIsDeterministicAndKeepsARestingSystemAtRest) {
    Simulation a(GetParam(), 1, {}, 0.0), b(GetParam(), 2, {}, 0.0);
    a.integrator->step(10);
    b.integrator->step(10);
    const Snapshot s = snapshot(*a.context, *a.integrator), t = snapshot(*b.context, *b.integrator);
    EXPECT_TRUE(s == t);  // no noise: the seed plays no role
    for (std::size_t i = 0; i < centres.size(); i++)
        EXPECT_EQ(s.positions[i], centres[i]);  // at the trap centres, at rest, with a fluid at rest
    EXPECT_EQ(a.integrator->getFluidKineticEnergy(), 0.0);
}

TEST_P(Behaviour, ParametersCanChangeBetweenSteps) {
    Simulation a(GetParam(), 4);
    a.integrator->step(5);
    a.integrator->setStepSize(0.1);
    a.integrator->setDrag(5e4);
    a.integrator->setTemperature(350.0);
    a.integrator->setFluidScheme("euler-maruyama");
    a.integrator->step(5);
    EXPECT_NEAR(a.context->getState(0).getTime(), 5 * 0.5 + 5 * 0.1, 1e-12);
    // A change that makes an explicit scheme unstable is refused at the next step.
    a.integrator->setStepSize(0.25);
    EXPECT_THROW(a.integrator->step(1), OpenMM::OpenMMException);
    a.integrator->setStepSize(0.1);
    // The grid cannot change at all once bound: refused in the setter, and the integrator keeps its grid.
    EXPECT_THROW(a.integrator->setGridSize({8, 8, 8}), OpenMM::OpenMMException);
    EXPECT_THROW(a.integrator->setGridSpacing(0.5), OpenMM::OpenMMException);
    EXPECT_EQ(a.integrator->getGridSize(), std::vector<int>({8, 8, 6}));
    EXPECT_NO_THROW(a.integrator->step(1));
}

TEST_P(Behaviour, FluidVelocityRoundTripsAndIsProjected) {
    Simulation a(GetParam(), 4);
    std::vector<double> u, v, w;
    a.integrator->getFluidVelocity(u, v, w);
    ASSERT_EQ(u.size(), 8u * 8 * 6);
    ASSERT_EQ(w.size(), 8u * 8 * 5);
    a.integrator->setFluidVelocity(u, v, w);
    std::vector<double> u2, v2, w2;
    a.integrator->getFluidVelocity(u2, v2, w2);
    for (std::size_t i = 0; i < u.size(); i++)
        EXPECT_NEAR(u2[i], u[i], 1e-12);
    // A uniform w is not divergence-free next to the walls: it is projected away entirely.
    std::fill(w.begin(), w.end(), 1.0);
    std::fill(u.begin(), u.end(), 0.0);
    std::fill(v.begin(), v.end(), 0.0);
    a.integrator->setFluidVelocity(u, v, w);
    a.integrator->getFluidVelocity(u2, v2, w2);
    for (double x : w2)
        EXPECT_NEAR(x, 0.0, 1e-12);
}

INSTANTIATE_TEST_SUITE_P(Platforms, Behaviour, ::testing::ValuesIn(platformNames()));
