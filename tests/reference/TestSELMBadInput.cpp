// Every bad input raises an OpenMMException that names the parameter (or particle), the value and what is allowed.
#include "ExpectError.h"
#include "SELMTestSystems.h"
#include <cmath>
#include <gtest/gtest.h>
#include <limits>
#include <random>
#include <sstream>

using namespace SELM;
using namespace SELM::Test;
using OpenMM::Vec3;

namespace {

const Channel channel{8, 8, 6, 1.0};

class BadInput : public ::testing::TestWithParam<std::string> {
protected:
    void SetUp() override { loadPlugins(); }
    OpenMM::Platform& platform() { return OpenMM::Platform::getPlatformByName(GetParam()); }
};

} // namespace

TEST(BadParameters, SettersNameTheParameterTheValueAndTheRange) {
    const std::vector<int> n = {8, 8, 6};
    expectError([&] { SELMChannelIntegrator(-0.1, 300, n, 1.0, 602.2, 602.2, 1e4); }, {"stepSize", "-0.1", "> 0"});
    expectError([&] { SELMChannelIntegrator(0.0, 300, n, 1.0, 602.2, 602.2, 1e4); }, {"stepSize", "0", "> 0"});
    expectError([&] { SELMChannelIntegrator(0.1, -1, n, 1.0, 602.2, 602.2, 1e4); }, {"temperature", "-1", ">= 0"});
    expectError([&] { SELMChannelIntegrator(0.1, 300, n, 0.0, 602.2, 602.2, 1e4); }, {"gridSpacing", "0", "[1e-06, 1e+06]"});
    expectError([&] { SELMChannelIntegrator(0.1, 300, n, 1.0, -5, 602.2, 1e4); }, {"fluidDensity", "-5", "> 0"});
    expectError([&] { SELMChannelIntegrator(0.1, 300, n, 1.0, 602.2, 0.0, 1e4); }, {"fluidViscosity", "0", "> 0"});
    expectError([&] { SELMChannelIntegrator(0.1, 300, n, 1.0, 602.2, 602.2, -3); }, {"drag", "-3", "> 0"});
    expectError([&] { SELMChannelIntegrator(std::nan(""), 300, n, 1.0, 602.2, 602.2, 1e4); }, {"stepSize", "nan"});
    expectError([&] { SELMChannelIntegrator(0.1, 300, {8, 8, 1}, 1.0, 602.2, 602.2, 1e4); }, {"gridSize", "(8, 8, 1)", "Nz >= 2"});
    expectError([&] { SELMChannelIntegrator(0.1, 300, {3, 8, 4}, 1.0, 602.2, 602.2, 1e4); }, {"gridSize", "(3, 8, 4)", "Nx >= 4"});
    expectError([&] { SELMChannelIntegrator(0.1, 300, {8, 8}, 1.0, 602.2, 602.2, 1e4); }, {"gridSize", "three"});
    SELMChannelIntegrator integrator(0.1, 300, n, 1.0, 602.2, 602.2, 1e4);
    expectError([&] { integrator.setFluidScheme("runge-kutta"); }, {"fluidScheme", "runge-kutta", "crank-nicolson", "euler-maruyama"});
    expectError([&] { integrator.setExchangeScheme("magic"); }, {"exchangeScheme", "magic", "midpoint", "backward-euler", "explicit"});
    expectError([&] { integrator.setExchangeTolerance(2.0); }, {"exchangeTolerance", "(0, 1)"});
    expectError([&] { integrator.step(1); }, {"not bound to a Context"});
}

TEST_P(BadInput, BoxMustMatchTheGrid) {
    auto system = trappedParticles(channel, {Vec3(4, 4, 3)}, 1000.0, 10.0);
    system->setDefaultPeriodicBoxVectors(Vec3(9, 0, 0), Vec3(0, 8, 0), Vec3(0, 0, 10));
    auto integrator = waterIntegrator(channel, 0.5, 1e4);
    expectError([&] { OpenMM::Context context(*system, *integrator, platform()); }, {"periodic box", "Nx*h = 8"});
    system->setDefaultPeriodicBoxVectors(Vec3(8, 0, 0), Vec3(0, 8, 0), Vec3(0, 0, 5));
    auto integrator2 = waterIntegrator(channel, 0.5, 1e4);
    expectError([&] { OpenMM::Context context(*system, *integrator2, platform()); }, {"periodic box", "Nz*h = 6"});
}

TEST_P(BadInput, ParticleOutsideTheChannelIsNamed) {
    auto system = trappedParticles(channel, {Vec3(4, 4, 3), Vec3(4, 4, 3)}, 1000.0, 10.0);
    auto integrator = waterIntegrator(channel, 0.5, 1e4);
    OpenMM::Context context(*system, *integrator, platform());
    context.setPositions({Vec3(4, 4, 3), Vec3(2, 2, 6.5)});
    expectError([&] { integrator->step(1); }, {"particle 1", "outside the channel", "z = 6.5", "0 < z < 6"});
    // A particle driven through the wall during a run is caught at the step it leaves.
    context.setPositions({Vec3(4, 4, 3), Vec3(2, 2, 5.9)});
    context.setVelocities({Vec3(), Vec3(0, 0, 5.0)});
    expectError([&] { integrator->step(10); }, {"particle 1", "outside the channel"});
}

TEST_P(BadInput, NonFiniteStateStopsWithAClearError) {
    auto system = trappedParticles(channel, {Vec3(4, 4, 3)}, 1000.0, 10.0);
    auto integrator = waterIntegrator(channel, 0.5, 1e4);
    OpenMM::Context context(*system, *integrator, platform());
    context.setPositions({Vec3(4, 4, 3)});
    context.setVelocities({Vec3(std::numeric_limits<double>::quiet_NaN(), 0, 0)});
    expectError([&] { integrator->step(1); }, {"unstable", "particle 0", "nan"});
}

TEST_P(BadInput, ExplicitSchemesOutsideTheirLimitsAreRefusedAndNameTheStableChoice) {
    auto system = trappedParticles(channel, {Vec3(4, 4, 3)}, 1000.0, 10.0);
    // nu dt / h^2 = 1 > 1/6 for the paper's Euler-Maruyama fluid step: refused when the Context is made.
    auto fluid = waterIntegrator(channel, 1.0, 10.0);
    fluid->setFluidScheme("euler-maruyama");
    expectError([&] { OpenMM::Context context(*system, *fluid, platform()); }, {"euler-maruyama", "1/6", "crank-nicolson"});
    // drag dt / m = 10, far past explicit Euler-Maruyama for the exchange.
    auto exchange = waterIntegrator(channel, 0.1, 1e5);
    exchange->setExchangeScheme("explicit");
    expectError([&] { OpenMM::Context context(*system, *exchange, platform()); }, {"explicit", "< 2", "midpoint"});
}

TEST_P(BadInput, AChangePastAStabilityLimitIsRefusedAtEveryStepUntilUndone) {
    auto system = trappedParticles(channel, {Vec3(4, 4, 3)}, 1000.0, 10.0);
    auto integrator = waterIntegrator(channel, 1.0, 10.0);  // nu dt / h^2 = 1: stable for crank-nicolson only
    OpenMM::Context context(*system, *integrator, platform());
    context.setPositions({Vec3(4, 4, 3)});
    integrator->step(1);
    integrator->setFluidScheme("euler-maruyama");
    // Refused at the step after the change, and at every later one: the refusal does not adopt the parameters.
    for (int attempt = 0; attempt < 2; attempt++)
        expectError([&] { integrator->step(1); }, {"euler-maruyama", "1/6"});
    integrator->setFluidScheme("crank-nicolson");
    integrator->step(1);
    EXPECT_EQ(context.getState(0).getStepCount(), 2);
}

TEST_P(BadInput, ConstraintsAreRefused) {
    auto system = trappedParticles(channel, {Vec3(4, 4, 3), Vec3(4, 4, 4)}, 1000.0, 10.0);
    system->addConstraint(0, 1, 1.0);
    auto integrator = waterIntegrator(channel, 0.5, 1e4);
    expectError([&] { OpenMM::Context context(*system, *integrator, platform()); }, {"constraints", "HarmonicBondForce"});
}

TEST_P(BadInput, AFluidVelocityWhoseEnergyOrProjectionWouldOverflowIsRefusedNamingTheFaceAndTheBound) {
    auto system = trappedParticles(channel, {Vec3(4, 4, 3)}, 1000.0, 10.0);
    auto integrator = waterIntegrator(channel, 0.5, 1e4);
    OpenMM::Context context(*system, *integrator, platform());
    context.setPositions({Vec3(4, 4, 3)});
    std::vector<double> u, v, w;
    integrator->getFluidVelocity(u, v, w);
    const std::vector<double> u0 = u, v0 = v, w0 = w;
    // 8 8 6 faces of u and of v, 8 8 5 of w; cells of 602.2 Da.
    const double bound = std::sqrt(std::numeric_limits<double>::max() / ((8 * 8 * 6 * 2 + 8 * 8 * 5) * 602.2));
    std::ostringstream range;
    range << "on this grid every fluid velocity must lie in [-" << bound << ", " << bound << "] nm/ps";
    // 1e308 is finite; alone at one face its projection and kinetic energy were NaN.
    u[(1 * 8 + 2) * 6 + 3] = 1e308;
    expectError([&] { integrator->setFluidVelocity(u, v, w); },
                {"setFluidVelocity: u is too large at face 63 = [1, 2, 3] (i, j, k): 1e+308 nm/ps", range.str(), "kinetic energy"});
    u = u0;
    w[(7 * 8 + 0) * 5 + 4] = -1.01 * bound;
    expectError([&] { integrator->setFluidVelocity(u, v, w); }, {"setFluidVelocity: w is too large at face 284 = [7, 0, 4] (i, j, k)", range.str()});
    std::vector<double> u1, v1, w1;
    integrator->getFluidVelocity(u1, v1, w1);
    EXPECT_TRUE(u1 == u0 && v1 == v0 && w1 == w0) << "a refusal changed the fluid";
    // Every face just inside the bound, of random sign: the projected field and its kinetic energy are finite.
    std::mt19937_64 rng(5);
    for (std::vector<double>* field : {&u, &v, &w})
        for (double& x : *field)
            x = (rng() % 2 ? 0.99 : -0.99) * bound;
    integrator->setFluidVelocity(u, v, w);
    integrator->getFluidVelocity(u1, v1, w1);
    for (const std::vector<double>* field : {&u1, &v1, &w1})
        for (double x : *field)
            ASSERT_TRUE(std::isfinite(x));
    const double energy = integrator->getFluidKineticEnergy();
    EXPECT_TRUE(std::isfinite(energy) && energy > 0) << energy;
}

INSTANTIATE_TEST_SUITE_P(Platforms, BadInput, ::testing::ValuesIn(platformNames()));
