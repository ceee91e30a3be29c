// Each particle's own drag (setParticleDrag) through OpenMM, on every platform: its checks, the default, equal drags
// set per particle giving the integrator's drag bit for bit, a change on a bound integrator, checkpoints, the steady
// probe M F + F_i/drag_i, and a three-species mixture with drags over six decades at equilibrium.
#include "ExpectError.h"
#include "SELMTestSystems.h"
#include "BatchMean.h"
#include "selm/CheckpointFormat.h"
#include <SimTKOpenMMRealType.h>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <gtest/gtest.h>
#include <limits>
#include <map>
#include <sstream>

using namespace SELM;
using namespace SELM::Test;
using OpenMM::Vec3;

namespace {

const Channel channel{8, 8, 6, 1.0};
const std::vector<Vec3> centres = {Vec3(2.1, 3.2, 2.5), Vec3(2.8, 3.6, 3.1), Vec3(6.0, 6.1, 1.2), Vec3(5.2, 1.9, 4.4)};

struct Snapshot {
    std::vector<Vec3> positions, velocities;
    std::vector<double> u, v, w;
    bool operator==(const Snapshot& o) const { return positions == o.positions && velocities == o.velocities && u == o.u && v == o.v && w == o.w; }
};

/** A scheme family: fluid and exchange scheme and a step within the explicit schemes' limits. */
struct Scheme {
    std::string fluid, exchange;
    double dt;
};
const std::vector<Scheme> schemes = {
    {"crank-nicolson", "midpoint", 0.5}, {"crank-nicolson", "backward-euler", 0.5}, {"euler-maruyama", "explicit", 0.05}, {"steady-stokes", "midpoint", 0.5}};

struct Simulation {
    std::unique_ptr<OpenMM::System> system;
    std::unique_ptr<SELMChannelIntegrator> integrator;
    std::unique_ptr<OpenMM::Context> context;
    /** drags: each particle's own (none where 0); set before the Context exists. */
    Simulation(const std::string& platform, const Scheme& scheme, double drag, const std::vector<double>& drags = {}) {
        system = trappedParticles(channel, centres, 2000.0, 300.0);
        system->setParticleMass(3, 0.0);  // a fixed particle
        integrator = waterIntegrator(channel, scheme.dt, drag);
        integrator->setFluidScheme(scheme.fluid);
        integrator->setExchangeScheme(scheme.exchange);
        integrator->setRandomNumberSeed(23);
        integrator->setExchangeTolerance(1e-10);
        integrator->setDeterministicTransforms(true);  // the CPU platform's plans without timing them: quick Contexts
        for (std::size_t i = 0; i < drags.size(); i++)
            if (drags[i] != 0.0)
                integrator->setParticleDrag((int) i, drags[i]);
        // One thread: a team's workers, which spin between the step's loops, cost more than they give on so small a grid.
        std::map<std::string, std::string> properties;
        if (platform == "CPU")
            properties["Threads"] = "1";
        context = std::make_unique<OpenMM::Context>(*system, *integrator, OpenMM::Platform::getPlatformByName(platform), properties);
        std::vector<Vec3> start = centres;
        for (std::size_t i = 0; i < 3; i++)
            start[i] += Vec3(0.1 * std::sin(i), 0.1 * std::cos(i), 0.05);
        context->setPositions(start);
        context->setVelocities({Vec3(0.01, 0.02, -0.01), Vec3(-0.02, 0.0, 0.01), Vec3(0.0, 0.01, 0.02), Vec3()});
    }
    Snapshot snapshot() {
        Snapshot s;
        const OpenMM::State state = context->getState(OpenMM::State::Positions | OpenMM::State::Velocities);
        s.positions = state.getPositions();
        s.velocities = state.getVelocities();
        integrator->getFluidVelocity(s.u, s.v, s.w);
        return s;
    }
};

class ParticleDrags : public ::testing::TestWithParam<std::string> {
protected:
    void SetUp() override { loadPlugins(); }
};

} // namespace

TEST(ParticleDragSettings, TheDefaultIsTheIntegratorsDragAndBadInputIsNamed) {
    loadPlugins();
    SELMChannelIntegrator integrator(0.5, 298.15, {8, 8, 6}, 1.0, 602.2, 602.2, 2e4);
    EXPECT_EQ(integrator.getParticleDrag(5), 2e4);
    integrator.setParticleDrag(5, 3e3);
    EXPECT_EQ(integrator.getParticleDrag(5), 3e3);
    integrator.setDrag(4e4);  // the default of the others only
    EXPECT_EQ(integrator.getParticleDrag(5), 3e3);
    EXPECT_EQ(integrator.getParticleDrag(4), 4e4);
    EXPECT_EQ(integrator.getParticleDrags().size(), 1u);
    expectError([&] { integrator.setParticleDrag(-1, 1e3); }, {"setParticleDrag", "particle index -1 is out of range", ">= 0"});
    expectError([&] { integrator.getParticleDrag(-2); }, {"getParticleDrag", "particle index -2 is out of range"});
    for (double bad : {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity()})
        expectError([&] { integrator.setParticleDrag(2, bad); }, {"particleDrag(2) = ", "Da/ps is not allowed", "finite number > 0"});
    EXPECT_EQ(integrator.getParticleDrag(2), 4e4);  // a refused value is not kept
    // An index past the System: refused at Context creation (4 particles), and in the setter once bound.
    auto system = trappedParticles(channel, centres, 2000.0, 300.0);
    expectError([&] { OpenMM::Context(*system, integrator, OpenMM::Platform::getPlatformByName("Reference")); },
                {"setParticleDrag: particle index 5 is out of range; the System has 4 particles (indices 0 to 3)"});
    SELMChannelIntegrator bound(0.5, 298.15, {8, 8, 6}, 1.0, 602.2, 602.2, 2e4);
    OpenMM::Context context(*system, bound, OpenMM::Platform::getPlatformByName("Reference"));
    context.setPositions(centres);
    expectError([&] { bound.setParticleDrag(4, 1e3); }, {"setParticleDrag: particle index 4 is out of range; the System has 4 particles (indices 0 to 3)"});
    expectError([&] { bound.getParticleDrag(4); }, {"getParticleDrag: particle index 4 is out of range"});
    // A drag whose products with the other parameters are not normal doubles is refused at the next step.
    bound.setParticleDrag(1, 1e-306);
    expectError([&] { bound.step(1); }, {"particleDrag(1)*stepSize/(fluidDensity*gridSpacing^3)", "not a normal double"});
}

TEST_P(ParticleDrags, EqualDragsSetPerParticleAreBitIdenticalToTheIntegratorsDrag) {
    for (const Scheme& scheme : schemes) {
        // The integrator's drag 3e4; every particle's own 3e4 on an integrator of drag 7e3; 3e4 set on particles 0 and 2 only.
        Simulation one(GetParam(), scheme, 3e4), each(GetParam(), scheme, 7e3, {3e4, 3e4, 3e4, 3e4}), some(GetParam(), scheme, 3e4, {3e4, 0.0, 3e4});
        Simulation other(GetParam(), scheme, 3e4, {3e4, 2e3, 3e4});
        for (Simulation* s : {&one, &each, &some, &other})
            s->integrator->step(20);
        const Snapshot reference = one.snapshot();
        EXPECT_TRUE(each.snapshot() == reference) << scheme.fluid << " " << scheme.exchange;
        EXPECT_TRUE(some.snapshot() == reference) << scheme.fluid << " " << scheme.exchange;
        // An unequal drag changes the trajectory (but for steady-stokes, whose drag is infinite).
        EXPECT_EQ(other.snapshot() == reference, scheme.fluid == "steady-stokes") << scheme.fluid << " " << scheme.exchange;
    }
}

TEST_P(ParticleDrags, AChangeOnABoundIntegratorIsTheNextStepsAndCheckpointsCarryTheDrags) {
    const Scheme& scheme = schemes[0];
    const std::vector<double> first = {3e4, 2e3, 5e5}, second = {6e2, 2e3, 5e5};
    // Set on a bound integrator before its first step: the same trajectory as set before the Context existed.
    Simulation fromStart(GetParam(), scheme, 3e4, second), changed(GetParam(), scheme, 3e4, first);
    changed.integrator->setParticleDrag(0, second[0]);
    fromStart.integrator->step(10);
    changed.integrator->step(10);
    EXPECT_TRUE(changed.snapshot() == fromStart.snapshot());
    // A checkpoint carries the drags: loaded into a Context whose integrator has others, the run continues bit for bit.
    std::stringstream checkpoint;
    changed.context->createCheckpoint(checkpoint);
    changed.integrator->step(10);
    const Snapshot uninterrupted = changed.snapshot();
    Simulation target(GetParam(), scheme, 3e4, {1e3, 1e3, 1e3, 1e3});
    target.context->loadCheckpoint(checkpoint);
    for (int i = 0; i < 3; i++)
        EXPECT_EQ(target.integrator->getParticleDrag(i), second[i]) << "particle " << i;
    EXPECT_EQ(target.integrator->getParticleDrag(3), 3e4);
    target.integrator->step(10);
    EXPECT_TRUE(target.snapshot() == uninterrupted);
}

TEST_P(ParticleDrags, AVersionTwoCheckpointLoadsWithNoParticleDrags) {
    // A block of format version 2 (no flow, no drag record) made from this build's block of a channel at rest without
    // particle drags: its payload less the flow at rest and the empty record's count, reframed.
    Simulation source(GetParam(), schemes[0], 3e4);
    source.integrator->step(3);
    std::stringstream out;
    source.context->createCheckpoint(out);
    std::string checkpoint = out.str();
    const std::size_t tag = checkpoint.find("SELMCKPT");
    ASSERT_NE(tag, std::string::npos);
    std::uint32_t version;
    std::uint64_t length;
    std::memcpy(&version, &checkpoint[tag + 8], sizeof version);
    std::memcpy(&length, &checkpoint[tag + 12], sizeof length);
    ASSERT_EQ(version, CheckpointFormat::Version);
    const std::string payload = checkpoint.substr(tag + 20, length);
    const std::size_t flowAndCount = 6 * sizeof(double) + sizeof(std::uint64_t);
    ASSERT_EQ(payload.substr(payload.size() - flowAndCount), std::string(flowAndCount, '\0'));  // at rest, no drags
    const std::string old = payload.substr(0, payload.size() - flowAndCount);
    std::string block = "SELMCKPT";
    const std::uint32_t two = 2;
    const std::uint64_t oldLength = old.size(), sum = CheckpointFormat::checksum(old.data(), old.size());
    block.append(reinterpret_cast<const char*>(&two), sizeof two).append(reinterpret_cast<const char*>(&oldLength), sizeof oldLength).append(old);
    block.append(reinterpret_cast<const char*>(&sum), sizeof sum);
    checkpoint.replace(tag, 20 + length + 8, block);
    Simulation target(GetParam(), schemes[0], 3e4, {1e3, 2e3});
    std::stringstream in(checkpoint);
    target.context->loadCheckpoint(in);
    EXPECT_TRUE(target.integrator->getParticleDrags().empty());
    source.integrator->step(5);
    target.integrator->step(5);
    EXPECT_TRUE(target.snapshot() == source.snapshot());
}

TEST_P(ParticleDrags, TheSteadyProbeIsTheGrandMobilityPlusEachParticlesOwnSlip) {
    // M F from the quasi-steady scheme's probe; F_i/drag_i with drags over six decades; to round-off.
    const std::vector<double> drags = {3e1, 3e7, 0.0};
    Simulation inertial(GetParam(), schemes[0], 3e4, drags), quasiSteady(GetParam(), schemes[3], 3e4, drags);
    const std::vector<Vec3> forces = {Vec3(1.0, -0.5, 0.3), Vec3(0.2, 0.7, -1.1), Vec3(-0.4, 0.1, 0.9), Vec3(5.0, 5.0, 5.0)};
    std::vector<Vec3> velocities, mobility;
    inertial.integrator->computeSteadyVelocities(forces, velocities);
    quasiSteady.integrator->computeSteadyVelocities(forces, mobility);
    double largest = 0.0, error = 0.0;
    for (int i = 0; i < 3; i++) {
        const Vec3 expected = mobility[i] + forces[i] / inertial.integrator->getParticleDrag(i);
        largest = std::max(largest, std::sqrt(expected.dot(expected)));
        error = std::max(error, std::sqrt((velocities[i] - expected).dot(velocities[i] - expected)));
    }
    EXPECT_LT(error, 1e-14 * largest);
    EXPECT_EQ(velocities[3], Vec3()) << "the fixed particle";
}

INSTANTIATE_TEST_SUITE_P(Platforms, ParticleDrags, ::testing::ValuesIn(platformNames()));

TEST(ParticleDragMixture, ThreeSpeciesWithDragsOverSixDecadesSampleGibbsBoltzmann) {
    // Beads of three masses in harmonic traps, with drags 6e2, 6e5 and 6e8 Da/ps (drag dt/m 0.3, 100 and 3e4, from
    // underdamped in the trap to moving with the fluid) under the midpoint exchange: <x^2>/(kT/K) and <v^2>/(kT/m)
    // of each species at 1 within 4 standard errors (batch means; each standard error below 2%, so that the test can
    // tell a wrong noise amplitude, off by a factor of 10 to 1e6 here, or a temperature off by 8%). Reference only:
    // the CPU platform agrees with it to round-off (TestCpuMatchesReference).
    loadPlugins();
    const Channel c{16, 16, 8, 1.0};
    std::vector<Vec3> sites;
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++)
            for (double z0 : {2.3, 5.6})
                sites.push_back(Vec3(4 * i + 2.2, 4 * j + 1.7, z0));
    sites.resize(24);
    const double masses[3] = {2000.0, 6000.0, 18000.0}, drags[3] = {6e2, 6e5, 6e8};
    const double K = 6000.0, dt = 1.0, temperature = 298.15, kT = BOLTZ * temperature;
    auto system = trappedParticles(c, sites, 1.0, K);
    auto integrator = waterIntegrator(c, dt, 1e4, temperature);
    for (std::size_t p = 0; p < sites.size(); p++) {
        system->setParticleMass(p, masses[p % 3]);
        integrator->setParticleDrag((int) p, drags[p % 3]);
    }
    integrator->setRandomNumberSeed(8);
    OpenMM::Context context(*system, *integrator, OpenMM::Platform::getPlatformByName("Reference"));
    context.setPositions(sites);
    context.setVelocitiesToTemperature(temperature, 3);
    integrator->step(200);
    BatchMean position[3], velocity[3];
    const int steps = 4000;
    for (int s = 0; s < steps; s++) {
        integrator->step(1);
        const OpenMM::State state = context.getState(OpenMM::State::Positions | OpenMM::State::Velocities);
        double x2[3] = {0, 0, 0}, v2[3] = {0, 0, 0};
        for (std::size_t p = 0; p < sites.size(); p++) {
            const Vec3 d = state.getPositions()[p] - sites[p], v = state.getVelocities()[p];
            x2[p % 3] += d.dot(d);
            v2[p % 3] += v.dot(v);
        }
        for (int k = 0; k < 3; k++) {
            const double samples = 3.0 * sites.size() / 3;
            position[k].add(x2[k] / samples / (kT / K));
            velocity[k].add(v2[k] / samples / (kT / masses[k]));
        }
    }
    for (int k = 0; k < 3; k++) {
        std::printf("drag %.0e Da/ps, mass %.0f Da: <x^2>/(kT/K) = %.4f +- %.4f, <v^2>/(kT/m) = %.4f +- %.4f\n", drags[k], masses[k], position[k].mean(),
                    position[k].standardError(), velocity[k].mean(), velocity[k].standardError());
        EXPECT_LT(position[k].standardError(), 0.02) << "drag " << drags[k];
        EXPECT_LT(velocity[k].standardError(), 0.02) << "drag " << drags[k];
        EXPECT_NEAR(position[k].mean(), 1.0, 4 * position[k].standardError()) << "drag " << drags[k];
        EXPECT_NEAR(velocity[k].mean(), 1.0, 4 * velocity[k].standardError()) << "drag " << drags[k];
    }
    std::printf("mean exchange iterations of the last step: %d\n", integrator->getLastExchangeIterations());
}
