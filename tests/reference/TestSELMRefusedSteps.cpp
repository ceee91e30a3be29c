// A refused step leaves the state of its start, on every fluid scheme, exchange and host platform (the CPU kernel with
// its fluid step run in turn and left running beside the forces): positions, velocities, step-averaged velocities, the
// fluid (or the quasi-steady flow shown) and the step count, bit for bit; a run continued after the refusal is the run
// that never tried the step. A force too large for the step to stay finite is named, with its particle, as a
// non-finite one is.
#include "SELMTestSystems.h"
#include <gtest/gtest.h>
#include <tuple>

using namespace SELM;
using namespace SELM::Test;
using OpenMM::Vec3;

namespace {

const Channel channel{8, 8, 6, 1.0};


struct Setting {
    std::string platform, overlap, fluid, exchange;
    std::string name() const { return platform + (overlap.empty() ? "" : " overlap " + overlap) + " " + fluid + " " + exchange; }
};
void PrintTo(const Setting& s, std::ostream* out) { *out << s.name(); }

std::vector<Setting> settings() {
    std::vector<Setting> out;
    for (const auto& [platform, overlap] : std::vector<std::pair<std::string, std::string>>{{"Reference", ""}, {"CPU", "never"}, {"CPU", "always"}}) {
        for (const std::string fluid : {"crank-nicolson", "euler-maruyama"})
            for (const std::string exchange : {"midpoint", "backward-euler", "explicit"})
                out.push_back({platform, overlap, fluid, exchange});
        out.push_back({platform, overlap, "steady-stokes", "midpoint"});
    }
    return out;
}

struct BeadRun {
    explicit BeadRun(const Setting& s) : system(drivenBead(channel)), integrator(waterIntegrator(channel, 0.1, 1e3)) {
        integrator->setFluidScheme(s.fluid);
        integrator->setExchangeScheme(s.exchange);
        integrator->setRandomNumberSeed(17);
        integrator->setDeterministicTransforms(true);
        std::map<std::string, std::string> properties;
        if (s.platform == "CPU") {
            integrator->setFluidStepOverlap(s.overlap);
            properties["Threads"] = "2";
        }
        context = std::make_unique<OpenMM::Context>(*system, *integrator, OpenMM::Platform::getPlatformByName(s.platform), properties);
        context->setPositions({Vec3(1, 1, 3), Vec3(4.3, 4.6, 3.1)});
        context->setVelocities({Vec3(), Vec3(0.3, -0.2, 0.1)});
    }
    void force(double fx, double fy, double fz) {
        context->setParameter("fx", fx);
        context->setParameter("fy", fy);
        context->setParameter("fz", fz);
    }
    std::unique_ptr<OpenMM::System> system;
    std::unique_ptr<SELMChannelIntegrator> integrator;
    std::unique_ptr<OpenMM::Context> context;
};

struct Snapshot {
    explicit Snapshot(BeadRun& r) {
        const OpenMM::State s = r.context->getState(OpenMM::State::Positions | OpenMM::State::Velocities);
        positions = s.getPositions();
        velocities = s.getVelocities();
        steps = s.getStepCount();
        r.integrator->getStepAveragedVelocities(averaged);
        r.integrator->getFluidVelocity(u, v, w);
    }
    bool operator==(const Snapshot& o) const {
        return positions == o.positions && velocities == o.velocities && steps == o.steps && averaged == o.averaged && u == o.u && v == o.v && w == o.w;
    }
    std::vector<Vec3> positions, velocities, averaged;
    std::vector<double> u, v, w;
    long long steps = 0;
};

std::string refusal(BeadRun& r) {
    try {
        r.integrator->step(1);
    } catch (const OpenMM::OpenMMException& e) {
        return e.what();
    }
    return "";
}

class RefusedSteps : public ::testing::TestWithParam<Setting> {
protected:
    void SetUp() override { loadPlugins(); }
};

} // namespace

TEST_P(RefusedSteps, LeaveTheStateOfTheirStartAndTheRunGoesOnAsIfNotTried) {
    const Setting s = GetParam();
    const bool inertial = s.fluid != "steady-stokes";
    BeadRun run(s), uninterrupted(s);
    for (BeadRun* r : {&run, &uninterrupted}) {
        r->force(1.0, -2.0, 0.5);
        r->integrator->step(3);
    }
    const Snapshot start(run);
    ASSERT_TRUE(start == Snapshot(uninterrupted));

    // A force too large for the step: 1e200 kJ/mol/nm along the periodic x, where no wall stops the step first.
    run.force(1e200, -2.0, 0.5);
    std::string message = refusal(run);
    if (inertial) {
        EXPECT_NE(message.find("at step 3 the force on particle 1 is too large for the step to stay finite"), std::string::npos) << s.name() << ": " << message;
        EXPECT_NE(message.find("1e+200"), std::string::npos) << s.name() << ": " << message;
    } else {
        EXPECT_FALSE(message.empty()) << s.name() << ": the step with a force of 1e200 ran";
        std::cout << s.name() << ": " << message << std::endl;
    }
    EXPECT_TRUE(start == Snapshot(run)) << s.name() << ": the step refused for its force left a changed state";

    // A step refused at its end, after the exchange and the fluid step changed the state: the bead leaves through the
    // upper wall in the second half of the step (inertial: a velocity of 40 nm/ps up; quasi-steady, whose drag is infinite: a force up, M F about 90 nm/ps in this slit).
    run.force(1.0, -2.0, inertial ? 0.5 : 3e6);
    std::vector<Vec3> fast = start.velocities;
    if (inertial) {
        fast[1][2] = 40.0;
        run.context->setVelocities(fast);
    }
    const Snapshot beforeEnd(run);
    message = refusal(run);
    EXPECT_NE(message.find("particle 1 is outside the channel at the end of the step (step 3)"), std::string::npos) << s.name() << ": " << message;
    EXPECT_TRUE(beforeEnd == Snapshot(run)) << s.name() << ": the step refused at its end left a changed state";

    // Back to the forces and velocities of the start: the run is the one that never tried those steps.
    run.force(1.0, -2.0, 0.5);
    run.context->setVelocities(start.velocities);
    for (BeadRun* r : {&run, &uninterrupted})
        r->integrator->step(3);
    EXPECT_TRUE(Snapshot(run) == Snapshot(uninterrupted)) << s.name() << ": the run after the refusals differs from the uninterrupted one";
}

INSTANTIATE_TEST_SUITE_P(Settings, RefusedSteps, ::testing::ValuesIn(settings()), [](const ::testing::TestParamInfo<Setting>& info) {
    std::string n = info.param.name();
    for (char& c : n)
        if (!isalnum((unsigned char) c))
            c = '_';
    return n;
});
