// A non-finite force is refused at the start of the step with the step, the particle and the component, on every
// kernel, fluid scheme, exchange and platform; it never reaches a stencil index (no crash, no out-of-range read).
#include "SELMTestSystems.h"
#include <cmath>
#include <gtest/gtest.h>
#include <limits>
#include <tuple>

using namespace SELM;
using namespace SELM::Test;
using OpenMM::Vec3;

namespace {

const Channel channel{8, 8, 6, 1.0};

template <class F>
void expectError(F f, const std::vector<std::string>& fragments, const std::string& context) {
    try {
        f();
        ADD_FAILURE() << context << ": no exception; expected one mentioning '" << fragments[0] << "'";
    } catch (const OpenMM::OpenMMException& e) {
        const std::string message = e.what();
        for (const std::string& s : fragments)
            EXPECT_NE(message.find(s), std::string::npos) << context << ": '" << s << "' not in: " << message;
    }
}


const std::vector<Vec3> positions = {Vec3(1, 1, 3), Vec3(4.3, 4.6, 3.1)};

class NonFiniteForces : public ::testing::TestWithParam<std::tuple<std::string, std::string>> {
protected:
    void SetUp() override { loadPlugins(); }
};

} // namespace

TEST_P(NonFiniteForces, AreRefusedNamingTheStepTheParticleAndTheComponent) {
    const std::string platform = std::get<0>(GetParam()), kernel = std::get<1>(GetParam());
    const double inf = std::numeric_limits<double>::infinity();
    const std::vector<std::pair<double, std::string>> values = {{std::nan(""), "nan"}, {inf, "inf"}, {-inf, "-inf"}};
    for (const std::string fluid : {"crank-nicolson", "euler-maruyama", "steady-stokes"})
        for (const std::string exchange : {"midpoint", "backward-euler", "explicit"}) {
            auto system = drivenBead(channel);
            // nu dt/h^2 = 0.1 (euler-maruyama's limit is 1/6); drag dt/m = 0.1 (explicit's is about 1).
            auto integrator = waterIntegrator(channel, 0.1, 1e3);
            integrator->setKernel(kernel);
            integrator->setFluidScheme(fluid);
            integrator->setExchangeScheme(exchange);
            integrator->setRandomNumberSeed(5);
            OpenMM::Context context(*system, *integrator, OpenMM::Platform::getPlatformByName(platform));
            context.setPositions(positions);
            integrator->step(2);
            for (int c = 0; c < 3; c++)
                for (const auto& value : values) {
                    const std::string where = platform + " " + kernel + " " + fluid + " " + exchange + " " + "xyz"[c] + " = " + value.second;
                    for (int d = 0; d < 3; d++)
                        context.setParameter(std::string("f") + "xyz"[d], d == c ? value.first : 0.0);
                    expectError([&] { integrator->step(1); },
                                {"at step 2", "particle 1", std::string("its ") + "xyz"[c] + " component is " + value.second}, where);
                }
            // The refused steps changed nothing: the run goes on from where it was.
            for (const char* p : {"fx", "fy", "fz"})
                context.setParameter(p, 1.0);
            EXPECT_NO_THROW(integrator->step(1)) << platform << " " << kernel << " " << fluid << " " << exchange;
            EXPECT_EQ(context.getState(0).getStepCount(), 3);
        }
}

TEST_P(NonFiniteForces, SteadyVelocityProbeRefusesThem) {
    const std::string platform = std::get<0>(GetParam()), kernel = std::get<1>(GetParam());
    for (const std::string fluid : {"crank-nicolson", "steady-stokes"}) {
        auto system = drivenBead(channel);
        auto integrator = waterIntegrator(channel, 0.1, 1e3);
        integrator->setKernel(kernel);
        integrator->setFluidScheme(fluid);
        OpenMM::Context context(*system, *integrator, OpenMM::Platform::getPlatformByName(platform));
        context.setPositions(positions);
        std::vector<Vec3> velocities;
        expectError([&] { integrator->computeSteadyVelocities({Vec3(), Vec3(0, std::nan(""), 0)}, velocities); },
                    {"computeSteadyVelocities", "particle 1", "its y component is nan"}, platform + " " + fluid);
        expectError([&] { integrator->computeSteadyVelocities({Vec3(), Vec3(0, 0, -std::numeric_limits<double>::infinity())}, velocities); },
                    {"computeSteadyVelocities", "particle 1", "its z component is -inf"}, platform + " " + fluid);
        // A fixed particle's force is not used, so it may be anything.
        integrator->computeSteadyVelocities({Vec3(std::nan(""), 0, 0), Vec3(1, 0, 0)}, velocities);
        EXPECT_TRUE(std::isfinite(velocities[1][0]) && velocities[1][0] > 0.0);
    }
}

INSTANTIATE_TEST_SUITE_P(PlatformsAndKernels, NonFiniteForces,
                         ::testing::Combine(::testing::ValuesIn(platformNames()), ::testing::Values("peskin3", "peskin4", "peskin6")));
