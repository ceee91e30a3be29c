// Particles in harmonic traps, coupled to the fluctuating fluid with a drag far beyond the explicit
// limit (drag dt/m >= 100): position and velocity variances against kT/K and kT/m (within 2%), on
// every platform. The post-exchange velocity the integrator keeps is exact for a harmonic trap at any
// stable step, and so is the position (TIME-STEPPING.md; TimeStepScheme.h).
#include "SELMTestSystems.h"
#include "BatchMean.h"
#include "selm/GridFields.h"
#include "selm/StaggeredOperators.h"
#include <SimTKOpenMMRealType.h>
#include <cmath>
#include <gtest/gtest.h>

using namespace SELM;
using namespace SELM::Test;
using OpenMM::Vec3;

namespace {

class TrappedParticles : public ::testing::TestWithParam<std::string> {};

} // namespace

TEST_P(TrappedParticles, SampleGibbsBoltzmannWithStrongDrag) {
    loadPlugins();
    const Channel c{16, 16, 8, 1.0};
    std::vector<Vec3> centres;
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++)
            for (double z0 : {2.3, 5.6})
                centres.push_back(Vec3(4 * i + 2.2, 4 * j + 1.7, z0));
    const double mass = 6000.0, K = 12000.0, dt = 1.0, drag = 1e6, temperature = 298.15, kT = BOLTZ * temperature;
    ASSERT_GE(drag * dt / mass, 100.0);
    auto system = trappedParticles(c, centres, mass, K);
    auto integrator = waterIntegrator(c, dt, drag, temperature);
    integrator->setRandomNumberSeed(5);
    OpenMM::Context context(*system, *integrator, OpenMM::Platform::getPlatformByName(GetParam()));
    context.setPositions(centres);
    context.setVelocitiesToTemperature(temperature, 3);
    integrator->step(200);
    BatchMean position, velocity;
    const int steps = 6000;
    for (int s = 0; s < steps; s++) {
        integrator->step(1);
        const OpenMM::State state = context.getState(OpenMM::State::Positions | OpenMM::State::Velocities | OpenMM::State::Energy);
        double x2 = 0, v2 = 0, kinetic = 0;
        for (std::size_t p = 0; p < centres.size(); p++) {
            const Vec3 d = state.getPositions()[p] - centres[p], v = state.getVelocities()[p];
            x2 += d.dot(d);
            v2 += v.dot(v);
            kinetic += 0.5 * mass * v.dot(v);
        }
        ASSERT_NEAR(state.getKineticEnergy(), kinetic, 1e-10 * kinetic);
        position.add(x2 / (3 * centres.size()) / (kT / K));
        velocity.add(v2 / (3 * centres.size()) / (kT / mass));
    }
    // omega0 dt = 1.41. 2% tolerance, standard errors about 0.35% (position) and 0.23% (velocity): over 4 SE.
    EXPECT_LT(position.standardError(), 0.005);
    EXPECT_LT(velocity.standardError(), 0.005);
    EXPECT_NEAR(position.mean(), 1.0, 0.02) << "SE " << position.standardError();
    EXPECT_NEAR(velocity.mean(), 1.0, 0.02) << "SE " << velocity.standardError();
    std::printf("%s: <x^2>/(kT/K) = %.4f +- %.4f, <v^2>/(kT/m) = %.4f +- %.4f\n", GetParam().c_str(), position.mean(), position.standardError(),
                velocity.mean(), velocity.standardError());
}

TEST_P(TrappedParticles, FluidStaysDivergenceFreeAfterEveryStep) {
    loadPlugins();
    const Channel c{8, 6, 5, 0.8};
    const std::vector<Vec3> centres = {Vec3(3.1, 2.2, 2.0), Vec3(3.6, 2.5, 2.3), Vec3(1.0, 4.0, 0.3)};
    auto system = trappedParticles(c, centres, 3000.0, 500.0);
    auto integrator = waterIntegrator(c, 0.5, 1e5);
    integrator->setRandomNumberSeed(9);
    OpenMM::Context context(*system, *integrator, OpenMM::Platform::getPlatformByName(GetParam()));
    context.setPositions(centres);
    const ChannelGrid grid(c.nx, c.ny, c.nz, c.h);
    for (int s = 0; s < 50; s++) {
        integrator->step(1);
        FaceField u(grid);
        std::vector<double> a, b, w;
        integrator->getFluidVelocity(a, b, w);
        u[0].assign(a.begin(), a.end());
        u[1].assign(b.begin(), b.end());
        u[2].assign(w.begin(), w.end());
        CellField div;
        StaggeredOperators::divergence(grid, u, div);
        double maxDiv = 0;
        for (double d : div)
            maxDiv = std::max(maxDiv, std::abs(d));
        ASSERT_LT(maxDiv, 1e-12 * maxAbs(u) / c.h) << "step " << s;
    }
}

INSTANTIATE_TEST_SUITE_P(Platforms, TrappedParticles, ::testing::ValuesIn(platformNames()));
