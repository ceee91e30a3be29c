// The device backend on OpenMM's OpenCL platform against the Reference kernel, scheme by scheme (every fluid scheme,
// exchange, kernel and thermal forcing): the same seed gives the same trajectory to round-off, deterministic or noisy
// (the random numbers are the core's counter-based streams), in double precision over 100 steps, and to single
// precision's round-off in mixed and single (OpenMM's posq and velm in float); runs on OpenCL are bit-identical
// (fixed-point spreading); checkpoints continue bit-identically; the steady probe, the fluid's setters and a refused
// step behave as on the host.
#include "OpenCLTestSupport.h"
#include "CommonSELMKernels.h"
#include <cmath>
#include <gtest/gtest.h>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>


using namespace SELM;
using namespace SELM::Test;
using OpenMM::Vec3;

namespace {

const Channel channel{12, 10, 8, 1.0};

/** A combination of the schemes; between them the combinations below use every option. */
struct Scheme {
    std::string name, fluid, exchange, kernel, forcing;
    double dt;
};

const std::vector<Scheme>& schemes() {
    static const std::vector<Scheme> all = {
        {"default", "crank-nicolson", "midpoint", "peskin4", "spectral", 0.5},
        {"explicit", "euler-maruyama", "explicit", "peskin6", "stochastic-stress", 0.05},
        {"backwardEuler", "crank-nicolson", "backward-euler", "peskin3", "spectral", 0.5},
        {"steadyStokes", "steady-stokes", "midpoint", "peskin4", "spectral", 0.5},
        {"crankNicolsonStresses", "crank-nicolson", "midpoint", "peskin6", "stochastic-stress", 0.5},
        {"eulerMaruyamaSpectral", "euler-maruyama", "backward-euler", "peskin3", "spectral", 0.05},
        {"steadyStokesStresses", "steady-stokes", "midpoint", "peskin6", "stochastic-stress", 0.5},
    };
    return all;
}

struct Trajectory {
    std::vector<Vec3> positions, velocities, averaged;
    std::vector<double> u, v, w;
    int iterations;
    long long steps;
};

Trajectory trajectoryOf(OpenMM::Context& context, SELMChannelIntegrator& integrator) {
    Trajectory t;
    const OpenMM::State s = context.getState(OpenMM::State::Positions | OpenMM::State::Velocities);
    t.positions = s.getPositions();
    t.velocities = s.getVelocities();
    t.steps = s.getStepCount();
    integrator.getFluidVelocity(t.u, t.v, t.w);
    integrator.getStepAveragedVelocities(t.averaged);
    t.iterations = integrator.getLastExchangeIterations();
    return t;
}

struct ChannelRun {
    std::vector<Vec3> centres;
    std::unique_ptr<OpenMM::System> system;
    std::unique_ptr<SELMChannelIntegrator> integrator;
    std::unique_ptr<OpenMM::Context> context;
    // crossBoundary: one particle starts at x < 0 (the kernel's stencils wrap periodically).
    ChannelRun(const std::string& platform, double temperature, const Scheme& scheme, double tolerance = 1e-12, bool crossBoundary = true,
               const std::string& precision = "double") {
        for (int i = 0; i < 12; i++)
            // Overlapping kernels. OpenMM's OpenCL platform keeps per-particle force parameters in single precision: trap
            // centres exact in float keep the forces the same as on Reference.
            centres.push_back(Vec3(1.0 + 0.875 * i, 2.0 + 0.5625 * (i % 5), 1.5 + 0.375 * (i % 7)));
        system = trappedParticles(channel, centres, 3000.0, 400.0);
        system->setParticleMass(5, 0.0);  // one fixed particle
        integrator = waterIntegrator(channel, scheme.dt, 3e4, temperature);
        integrator->setFluidScheme(scheme.fluid);
        integrator->setExchangeScheme(scheme.exchange);
        integrator->setKernel(scheme.kernel);
        integrator->setThermalForcing(scheme.forcing);
        integrator->setRandomNumberSeed(12);
        integrator->setExchangeTolerance(tolerance);
        context = std::make_unique<OpenMM::Context>(*system, *integrator, OpenMM::Platform::getPlatformByName(platform), properties(platform, precision));
        std::vector<Vec3> start = centres, velocities;
        for (std::size_t i = 0; i < start.size(); i++) {
            start[i] += Vec3(0.1 * std::sin(i), 0.1 * std::cos(i), 0.05);
            velocities.push_back(Vec3(0.01 * std::cos(3.0 * i), 0.02, -0.01 * std::sin(i)));
        }
        if (crossBoundary)
            start[3][0] -= 4.0;  // across the periodic boundary (x < 0)
        context->setPositions(start);
        context->setVelocities(velocities);
    }
    Trajectory state() { return trajectoryOf(*context, *integrator); }
};

double relativeDifference(const std::vector<double>& a, const std::vector<double>& b) {
    double diff = 0, scale = 0;
    for (std::size_t i = 0; i < a.size(); i++) {
        diff = std::max(diff, std::abs(a[i] - b[i]));
        scale = std::max(scale, std::abs(b[i]));
    }
    return diff / scale;
}

std::vector<double> flat(const std::vector<Vec3>& a) {
    std::vector<double> x;
    for (const Vec3& r : a)
        for (int c = 0; c < 3; c++)
            x.push_back(r[c]);
    return x;
}

void expectAgreement(const Trajectory& a, const Trajectory& reference, double tolerance, const std::string& what) {
    std::cout << what << ": largest relative differences: positions " << relativeDifference(flat(a.positions), flat(reference.positions)) << ", velocities "
              << relativeDifference(flat(a.velocities), flat(reference.velocities)) << ", fluid u " << relativeDifference(a.u, reference.u) << ", w "
              << relativeDifference(a.w, reference.w) << std::endl;
    EXPECT_LT(relativeDifference(flat(a.positions), flat(reference.positions)), tolerance) << what;
    EXPECT_LT(relativeDifference(flat(a.velocities), flat(reference.velocities)), tolerance) << what;
    EXPECT_LT(relativeDifference(flat(a.averaged), flat(reference.averaged)), tolerance) << what;
    EXPECT_LT(relativeDifference(a.u, reference.u), tolerance) << what;
    EXPECT_LT(relativeDifference(a.v, reference.v), tolerance) << what;
    EXPECT_LT(relativeDifference(a.w, reference.w), tolerance) << what;
}

class EveryScheme : public ::testing::TestWithParam<Scheme> {};

} // namespace

TEST_P(EveryScheme, FollowsReferenceOver100StepsInDoubleAtZeroTemperatureAndWithNoise) {
    REQUIRE_OPENCL();
    const Scheme& scheme = GetParam();
    for (double temperature : {0.0, 298.15}) {
        ChannelRun reference("Reference", temperature, scheme), opencl("OpenCL", temperature, scheme);
        // The same initial fluid, drawn by the core's streams on each platform (none at 0 K).
        if (temperature > 0.0) {
            EXPECT_LT(relativeDifference(opencl.state().u, reference.state().u), 1e-12);
        }
        reference.integrator->step(100);
        opencl.integrator->step(100);
        const Trajectory r = reference.state(), o = opencl.state();
        expectAgreement(o, r, 1e-9, scheme.name + (temperature > 0 ? " at 298 K" : " at 0 K"));
        EXPECT_EQ(o.iterations, r.iterations) << scheme.name;
        // The fixed particle stayed.
        EXPECT_EQ(o.positions[5], reference.centres[5] + Vec3(0.1 * std::sin(5.0), 0.1 * std::cos(5.0), 0.05));
    }
}

TEST_P(EveryScheme, RunsInMixedAndSinglePrecision) {
    // OpenMM's posq in float (plus its float correction in mixed), velm in float in single: the SELM step itself stays
    // double, so the trajectory follows Reference to single precision's round-off of positions, velocities and
    // OpenMM's forces.
    REQUIRE_OPENCL();
    const Scheme& scheme = GetParam();
    ChannelRun reference("Reference", 0.0, scheme);
    reference.integrator->step(50);
    const Trajectory r = reference.state();
    for (const std::string precision : {"mixed", "single"}) {
        ChannelRun opencl("OpenCL", 0.0, scheme, 1e-12, true, precision);
        ASSERT_EQ(opencl.context->getPlatform().getPropertyValue(*opencl.context, "Precision"), precision);
        opencl.integrator->step(50);
        expectAgreement(opencl.state(), r, 1e-4, scheme.name + " in " + precision);
        const double kinetic = opencl.context->getState(OpenMM::State::Energy).getKineticEnergy();
        const double expected = reference.context->getState(OpenMM::State::Energy).getKineticEnergy();
        EXPECT_NEAR(kinetic, expected, 1e-4 * expected) << scheme.name << " in " << precision;
    }
}

namespace {
// Both flows, set on the bound integrator; the trajectory and the last step's wall stress.
struct FlowRun {
    ChannelRun run;
    FlowRun(const std::string& platform, double temperature, const Scheme& scheme, const std::string& precision = "double")
        : run(platform, temperature, scheme, 1e-12, true, precision) {
        run.integrator->setFluidBodyForce(Vec3(3.0, -1.5, 0.0));
        run.integrator->setWallVelocities(Vec3(0.05, 0.0, 0.0), Vec3(-0.02, 0.04, 0.0));
    }
    std::vector<double> stress() const {
        Vec3 lower, upper;
        run.integrator->getWallShearStress(lower, upper);
        return flat({lower, upper});
    }
};
} // namespace

TEST(OpenCLMatchesReference, FlowsAndTheirWallStressFollowReferenceInEveryFluidPath) {
    // The flow's forcing in the Laplacian pass (Euler-Maruyama) or the mean mode of the mode solve, the wall moments in
    // the mode solve or the reduction (Euler-Maruyama; a real-space stochastic-stress forcing), in each fluid scheme
    // (the exchanges do not touch the flow): the trajectory and the stress follow Reference in double with noise.
    REQUIRE_OPENCL();
    for (int s : {0, 3, 4, 5, 6}) {
        const Scheme& scheme = schemes()[s];
        FlowRun reference("Reference", 298.15, scheme), opencl("OpenCL", 298.15, scheme);
        reference.run.integrator->step(30);
        opencl.run.integrator->step(30);
        expectAgreement(opencl.run.state(), reference.run.state(), 1e-9, scheme.name + " with flows");
        const double stress = relativeDifference(opencl.stress(), reference.stress());
        std::cout << scheme.name << " with flows: wall stress relative difference " << stress << std::endl;
        EXPECT_LT(stress, 1e-7) << scheme.name;
    }
}

TEST(OpenCLMatchesReference, FlowsAndTheirWallStressInMixedAndSinglePrecision) {
    // The wall moments and the flow's forcing are the step's (double in every Precision): at 0 K the stress follows
    // Reference to single precision's round-off of OpenMM's particle arrays.
    REQUIRE_OPENCL();
    for (const Scheme& scheme : {schemes()[0], schemes()[6]}) {
        FlowRun reference("Reference", 0.0, scheme);
        reference.run.integrator->step(20);
        for (const std::string precision : {"mixed", "single"}) {
            FlowRun opencl("OpenCL", 0.0, scheme, precision);
            opencl.run.integrator->step(20);
            expectAgreement(opencl.run.state(), reference.run.state(), 1e-4, scheme.name + " with flows in " + precision);
            EXPECT_LT(relativeDifference(opencl.stress(), reference.stress()), 1e-4) << scheme.name << " in " << precision;
        }
    }
}

INSTANTIATE_TEST_SUITE_P(Schemes, EveryScheme, ::testing::ValuesIn(schemes()), [](const ::testing::TestParamInfo<Scheme>& info) { return info.param.name; });

TEST(OpenCLMatchesReference, TheMixedPrecisionCorrectionKeepsPositionsCloserThanSingle) {
    REQUIRE_OPENCL();
    const Scheme& scheme = schemes()[0];
    ChannelRun reference("Reference", 0.0, scheme);
    reference.integrator->step(100);
    const Trajectory r = reference.state();
    std::map<std::string, double> difference;
    for (const std::string precision : {"mixed", "single"}) {
        ChannelRun opencl("OpenCL", 0.0, scheme, 1e-12, true, precision);
        opencl.integrator->step(100);
        const Trajectory o = opencl.state();
        difference[precision] = relativeDifference(flat(o.positions), flat(r.positions));
        // The moving particles' positions carry the correction the step wrote in mixed (none is a float), and are
        // floats in single; the fixed one stayed where it was set.
        int floats = 0;
        for (int i = 0; i < 12; i++)
            for (int c = 0; c < 3; c++)
                if (i != 5)
                    floats += (o.positions[i][c] == (double) (float) o.positions[i][c]);
        EXPECT_EQ(floats, precision == "single" ? 33 : 0) << precision;
    }
    EXPECT_LT(difference["mixed"], 0.2 * difference["single"]);
}

TEST(OpenCLMatchesReference, TrajectoriesAgreeAcrossOpenMMsAtomReordering) {
    // With a cutoff force, OpenMM's OpenCL platform reorders the atoms in its arrays (and wraps their positions into
    // the box) every 250 steps: the backend's per-atom state and random numbers must follow the atoms.
    REQUIRE_OPENCL();
    for (const Scheme& scheme : {schemes()[0], schemes()[3]}) {
        // Every particle starts inside the box: once OpenMM has wrapped a particle's position into the box, its OpenCL
        // CustomExternalForce (the traps) sees the wrapped x (Reference sees the unwrapped one).
        ChannelRun reference("Reference", 298.15, scheme, 1e-12, false), opencl("OpenCL", 298.15, scheme, 1e-12, false);
        for (ChannelRun* run : {&reference, &opencl}) {
            auto* repulsion = new OpenMM::CustomNonbondedForce("0.0009765625/r^12");
            repulsion->setNonbondedMethod(OpenMM::CustomNonbondedForce::CutoffPeriodic);
            repulsion->setCutoffDistance(2.0);
            for (int i = 0; i < run->system->getNumParticles(); i++)
                repulsion->addParticle({});
            run->system->addForce(repulsion);
            run->context->reinitialize(true);
        }
        reference.integrator->step(260);
        opencl.integrator->step(260);
        expectAgreement(opencl.state(), reference.state(), 1e-9, scheme.name + " across reordering");
    }
}

TEST(OpenCLMatchesReference, ASolveLongerThanItsBudgetIsContinuedToTheSameResult) {
    // The device enqueues a budget of iterations, the most the last steps took plus one. After steps at a loose
    // tolerance a tight one needs more: the step ends unfinished, the solve continues and the rest of the step is
    // redone, and the result is Reference's. Steps within the budget wait for the device once each.
    REQUIRE_OPENCL();
    const Scheme& scheme = schemes()[0];
    ChannelRun reference("Reference", 298.15, scheme, 1e-4), opencl("OpenCL", 298.15, scheme, 1e-4);
    reference.integrator->step(4);
    opencl.integrator->step(4);
    const int loose = opencl.state().iterations;
    EXPECT_EQ(opencl.integrator->getStepProfile().at("synchronisations"), 1.0);
    for (ChannelRun* run : {&reference, &opencl}) {
        run->integrator->setExchangeTolerance(1e-14);
        run->integrator->step(1);
    }
    const Trajectory r = reference.state(), o = opencl.state();
    ASSERT_GT(r.iterations, loose + 1);
    EXPECT_EQ(o.iterations, r.iterations);
    expectAgreement(o, r, 1e-11, "a continued solve");
    EXPECT_GT(opencl.integrator->getStepProfile().at("synchronisations"), 1.0);  // per step over the five: the last waited more than once
}

TEST(OpenCLMatchesReference, RunsWithTheSameSeedAreBitIdentical) {
    REQUIRE_OPENCL();
    for (const Scheme& scheme : {schemes()[0], schemes()[3]}) {
        ChannelRun a("OpenCL", 298.15, scheme, 1e-6), b("OpenCL", 298.15, scheme, 1e-6);
        a.integrator->step(20);
        b.integrator->step(20);
        const Trajectory x = a.state(), y = b.state();
        EXPECT_EQ(x.positions, y.positions) << scheme.name;
        EXPECT_EQ(x.velocities, y.velocities) << scheme.name;
        EXPECT_EQ(x.u, y.u) << scheme.name;
        EXPECT_EQ(x.w, y.w) << scheme.name;
    }
}

TEST(OpenCLMatchesReference, CheckpointsContinueBitIdentically) {
    REQUIRE_OPENCL();
    ChannelRun run("OpenCL", 298.15, schemes()[0], 1e-6);
    run.integrator->step(10);
    std::stringstream checkpoint;
    run.context->createCheckpoint(checkpoint);
    run.integrator->step(10);
    const Trajectory uninterrupted = run.state();
    run.integrator->step(3);  // moves on, then back to the checkpoint
    run.context->loadCheckpoint(checkpoint);
    run.integrator->step(10);
    const Trajectory continued = run.state();
    EXPECT_EQ(continued.positions, uninterrupted.positions);
    EXPECT_EQ(continued.velocities, uninterrupted.velocities);
    EXPECT_EQ(continued.u, uninterrupted.u);
    EXPECT_EQ(continued.w, uninterrupted.w);
}

TEST(OpenCLMatchesReference, FluidSettersAndTheSteadyProbeMatchReference) {
    REQUIRE_OPENCL();
    for (const Scheme& scheme : {schemes()[0], schemes()[3], schemes()[4]}) {
        ChannelRun reference("Reference", 0.0, scheme), opencl("OpenCL", 0.0, scheme);
        std::vector<double> u(channel.nx * channel.ny * channel.nz), v(u.size()), w(channel.nx * channel.ny * (channel.nz - 1));
        for (std::size_t i = 0; i < u.size(); i++) {
            u[i] = std::sin(0.3 * i);
            v[i] = std::cos(0.7 * i);
        }
        for (std::size_t i = 0; i < w.size(); i++)
            w[i] = std::sin(1.1 * i + 0.2);
        for (ChannelRun* r : {&reference, &opencl})
            r->integrator->setFluidVelocity(u, v, w);
        EXPECT_LT(relativeDifference(opencl.state().u, reference.state().u), 1e-12);
        EXPECT_NEAR(opencl.integrator->getFluidKineticEnergy(), reference.integrator->getFluidKineticEnergy(),
                    1e-12 * reference.integrator->getFluidKineticEnergy());
        // The probe, on the device: a steady solve at the current positions (the slip F/drag absent under steady-stokes).
        std::vector<Vec3> forces(12), steadyR, steadyO;
        for (int i = 0; i < 12; i++)
            forces[i] = Vec3(std::sin(i), 1.0, std::cos(i));
        reference.integrator->computeSteadyVelocities(forces, steadyR);
        opencl.integrator->computeSteadyVelocities(forces, steadyO);
        EXPECT_LT(relativeDifference(flat(steadyO), flat(steadyR)), 1e-11) << scheme.name;
        EXPECT_EQ(steadyO[5], Vec3()) << "the fixed particle";
    }
}

TEST(OpenCLMatchesReference, EachParticlesOwnDragFollowsReferenceInEveryPrecision) {
    // Drags over six decades (3e4 down to 3e-2 Da/ps, set on the bound integrators), the same trajectory as Reference:
    // to 1e-9 in double over 40 noisy steps, with the same iterations, and to single precision's round-off in mixed and
    // single; then the steady probe M F + F_i/drag_i.
    REQUIRE_OPENCL();
    auto setDrags = [](ChannelRun& run) {
        for (int i = 0; i < 12; i++)
            run.integrator->setParticleDrag(i, 3e4 * std::pow(10.0, -(i % 7)));
    };
    for (const Scheme& scheme : {schemes()[0], schemes()[1], schemes()[2]}) {
        ChannelRun reference("Reference", 298.15, scheme), opencl("OpenCL", 298.15, scheme);
        for (ChannelRun* run : {&reference, &opencl}) {
            setDrags(*run);
            run->integrator->step(40);
        }
        const Trajectory r = reference.state(), o = opencl.state();
        expectAgreement(o, r, 1e-9, scheme.name + " with each particle's own drag");
        EXPECT_EQ(o.iterations, r.iterations) << scheme.name;
        std::vector<Vec3> forces(12), steadyR, steadyO;
        for (int i = 0; i < 12; i++)
            forces[i] = Vec3(std::sin(i), 1.0, std::cos(i));
        reference.integrator->computeSteadyVelocities(forces, steadyR);
        opencl.integrator->computeSteadyVelocities(forces, steadyO);
        EXPECT_LT(relativeDifference(flat(steadyO), flat(steadyR)), 1e-11) << scheme.name;
    }
    const Scheme& scheme = schemes()[0];
    ChannelRun reference("Reference", 0.0, scheme);
    setDrags(reference);
    reference.integrator->step(25);
    for (const std::string precision : {"mixed", "single"}) {
        ChannelRun opencl("OpenCL", 0.0, scheme, 1e-12, true, precision);
        setDrags(opencl);
        opencl.integrator->step(25);
        expectAgreement(opencl.state(), reference.state(), 1e-4, scheme.name + " with each particle's own drag in " + precision);
    }
}

namespace {

// SELMTestSystems' driven bead in a Context of its own.
struct DrivenBead {
    DrivenBead(const std::string& platform, const Scheme& scheme, const std::string& precision = "double") : system(drivenBead(channel)) {
        integrator = waterIntegrator(channel, 0.1, 1e3, 298.15);
        integrator->setFluidScheme(scheme.fluid);
        integrator->setExchangeScheme(scheme.exchange);
        integrator->setKernel(scheme.kernel);
        integrator->setThermalForcing(scheme.forcing);
        integrator->setRandomNumberSeed(31);
        integrator->setExchangeTolerance(1e-12);
        context = std::make_unique<OpenMM::Context>(*system, *integrator, OpenMM::Platform::getPlatformByName(platform), properties(platform, precision));
        context->setPositions({Vec3(1, 1, 3), Vec3(4.25, 4.5, 3.125)});
        context->setVelocities({Vec3(), Vec3(0.25, -0.125, 0.0625)});
        force(1.0, -2.0, 0.5);
    }
    void force(double fx, double fy, double fz) {
        context->setParameter("fx", fx);
        context->setParameter("fy", fy);
        context->setParameter("fz", fz);
    }
    std::string refusal() {
        try {
            integrator->step(1);
        } catch (const OpenMM::OpenMMException& e) {
            return e.what();
        }
        return "";
    }
    Trajectory state() { return trajectoryOf(*context, *integrator); }
    std::unique_ptr<OpenMM::System> system;
    std::unique_ptr<SELMChannelIntegrator> integrator;
    std::unique_ptr<OpenMM::Context> context;
};

bool identical(const Trajectory& a, const Trajectory& b) {
    return a.positions == b.positions && a.velocities == b.velocities && a.averaged == b.averaged && a.u == b.u && a.v == b.v && a.w == b.w &&
           a.steps == b.steps;
}

// The message up to the numbers that differ between OpenMM's platforms in their last digits.
std::string wordsOf(const std::string& m) { return m.substr(0, m.find_first_of("0123456789", m.find("step ") + 8)); }

} // namespace

TEST(OpenCLMatchesReference, ARefusedStepSaysWhatTheHostSaysLeavesTheStateOfItsStartAndTheRunGoesOnAsIfNotTried) {
    REQUIRE_OPENCL();
    // The first four combinations hold every fluid scheme and exchange.
    for (const Scheme& scheme : {schemes()[0], schemes()[1], schemes()[2], schemes()[3]}) {
        const bool inertial = scheme.fluid != "steady-stokes";
        std::map<std::string, std::vector<std::string>> messages;
        std::map<std::string, Trajectory> continued;
        for (const std::string platform : {"Reference", "OpenCL"}) {
            DrivenBead run(platform, scheme), uninterrupted(platform, scheme);
            for (DrivenBead* r : {&run, &uninterrupted})
                r->integrator->step(3);
            const Trajectory start = run.state();
            // Refused at the start: the bead below the lower wall.
            std::vector<Vec3> moved = start.positions;
            moved[1][2] = -0.5;
            run.context->setPositions(moved);
            const Trajectory below = run.state();
            messages[platform].push_back(run.refusal());
            EXPECT_TRUE(identical(below, run.state())) << scheme.name << " on " << platform << ": refused at the start";
            run.context->setPositions(start.positions);
            // Refused at the end, after the exchange and the fluid step changed the fluid: the bead leaves through the upper
            // wall in the second half of the step (quasi-steady, whose drag is infinite: pushed by a force).
            std::vector<Vec3> fast = start.velocities;
            fast[1][2] = 80.0;
            if (inertial)
                run.context->setVelocities(fast);
            else
                run.force(1.0, -2.0, 3e6);
            const Trajectory beforeEnd = run.state();
            messages[platform].push_back(run.refusal());
            EXPECT_TRUE(identical(beforeEnd, run.state())) << scheme.name << " on " << platform << ": refused at its end";
            run.context->setVelocities(start.velocities);
            run.force(1.0, -2.0, 0.5);
            if (inertial) {
                // An impulse too large for the step's sums: a velocity of 1e160 nm/ps along the periodic x.
                fast = start.velocities;
                fast[1][0] = 1e160;
                run.context->setVelocities(fast);
                const Trajectory tooFast = run.state();
                messages[platform].push_back(run.refusal());
                EXPECT_TRUE(identical(tooFast, run.state())) << scheme.name << " on " << platform << ": refused for its impulse";
                run.context->setVelocities(start.velocities);
            }
            EXPECT_TRUE(identical(start, run.state())) << scheme.name << " on " << platform;
            for (DrivenBead* r : {&run, &uninterrupted})
                r->integrator->step(5);
            EXPECT_TRUE(identical(run.state(), uninterrupted.state())) << scheme.name << " on " << platform << ": the run after the refusals";
            continued[platform] = run.state();
        }
        const std::vector<std::string>& host = messages["Reference"];
        const std::vector<std::string>& device = messages["OpenCL"];
        ASSERT_EQ(host.size(), device.size());
        EXPECT_NE(device[0].find("particle 1 is outside the channel at the start of the step"), std::string::npos) << device[0];
        EXPECT_NE(device[1].find("particle 1 is outside the channel at the end of the step"), std::string::npos) << device[1];
        if (inertial) {
            EXPECT_NE(device[2].find("at step 3 the force on particle 1 is too large for the step to stay finite"), std::string::npos) << device[2];
        }
        for (std::size_t k = 0; k < host.size(); k++)
            EXPECT_EQ(wordsOf(device[k]), wordsOf(host[k])) << scheme.name << "\n" << device[k] << "\n" << host[k];
        expectAgreement(continued["OpenCL"], continued["Reference"], 1e-9, scheme.name + " after refused steps");
    }
}

TEST(OpenCLMatchesReference, ANaNForceIsRefusedNamingItsParticleWithTheStateOfTheStepsStart) {
    REQUIRE_OPENCL();
    // OpenMM's OpenCL platform sums forces in 64-bit fixed point, where a NaN or a force past 2^31 kJ/mol/nm lands at
    // the end of the range; the step sees the saturated value and refuses, naming the particle, in every Precision.
    // Every Precision with the default schemes; the explicit and the quasi-steady step in double.
    for (const auto& [precision, scheme] : std::vector<std::pair<std::string, Scheme>>{
             {"single", schemes()[0]}, {"mixed", schemes()[0]}, {"double", schemes()[0]}, {"double", schemes()[1]}, {"double", schemes()[3]}}) {
        const std::string what = scheme.name + " in " + precision;
        DrivenBead run("OpenCL", scheme, precision), uninterrupted("OpenCL", scheme, precision);
        for (DrivenBead* r : {&run, &uninterrupted})
            r->integrator->step(2);
        const Trajectory start = run.state();
        for (const double f : {std::nan(""), 1e300, -1e12}) {
            run.force(1.0, f, 0.5);
            const std::string message = run.refusal();
            EXPECT_NE(message.find("at step 2 the force on particle 1 is not finite or beyond the range of OpenMM's fixed-point forces: its y component"),
                      std::string::npos)
                << what << " (" << f << "): " << message;
            EXPECT_TRUE(identical(start, run.state())) << what << " (" << f << ")";
        }
        run.force(1.0, -2.0, 0.5);
        for (DrivenBead* r : {&run, &uninterrupted})
            r->integrator->step(3);
        EXPECT_TRUE(identical(run.state(), uninterrupted.state())) << what << ": the Context goes on as if the steps had not been tried";
    }
}

TEST(OpenCLMatchesReference, ARefusalWhileTheExchangeSolveRunsLeavesNothingOfItForTheNextSteps) {
    REQUIRE_OPENCL();
    // At a tolerance far below the last steps', the solve outruns its budget of iterations; a refusal then finds it
    // unfinished, with its last spreading in the device's accumulator.
    DrivenBead run("OpenCL", schemes()[0]), uninterrupted("OpenCL", schemes()[0]);
    for (DrivenBead* r : {&run, &uninterrupted}) {
        r->integrator->setExchangeTolerance(1e-4);
        r->integrator->step(3);
        r->integrator->setExchangeTolerance(1e-14);
    }
    const Trajectory start = run.state();
    std::vector<Vec3> below = start.positions;
    below[1][2] = -0.5;
    run.context->setPositions(below);
    EXPECT_NE(run.refusal().find("particle 1 is outside the channel at the start of the step"), std::string::npos);
    run.context->setPositions(start.positions);
    for (DrivenBead* r : {&run, &uninterrupted})
        r->integrator->step(3);
    EXPECT_TRUE(identical(run.state(), uninterrupted.state()));
}

TEST(OpenCLMatchesReference, AKernelChangedOnABoundIntegratorIsTakenAsOnReference) {
    REQUIRE_OPENCL();
    Trajectory after[2];
    int n = 0;
    for (const std::string platform : {"Reference", "OpenCL"}) {
        ChannelRun run(platform, 298.15, schemes()[0]);
        run.integrator->step(3);
        run.integrator->setKernel("peskin6");  // wider stencils than the Context was made with
        run.integrator->step(3);
        run.integrator->setKernel("peskin3");
        run.integrator->step(3);
        after[n++] = run.state();
    }
    expectAgreement(after[1], after[0], 1e-9, "peskin4, then peskin6, then peskin3");
}

TEST(OpenCLMatchesReference, AFixedParticlesForceEntersNeitherTheProbeNorARefusal) {
    REQUIRE_OPENCL();
    std::map<std::string, std::vector<std::vector<Vec3>>> probes;
    std::map<std::string, std::string> refusals;
    for (const std::string platform : {"Reference", "OpenCL"}) {
        std::unique_ptr<OpenMM::System> system = drivenBead(channel);
        auto* onFixed = new OpenMM::CustomExternalForce("-g*x");
        onFixed->addGlobalParameter("g", 1.0);
        onFixed->addParticle(0, {});
        system->addForce(onFixed);
        std::unique_ptr<SELMChannelIntegrator> integrator = waterIntegrator(channel, 0.1, 1e3, 298.15);
        integrator->setRandomNumberSeed(31);
        OpenMM::Context context(*system, *integrator, OpenMM::Platform::getPlatformByName(platform), properties(platform, "double"));
        context.setPositions({Vec3(1, 1, 3), Vec3(4.25, 4.5, 3.125)});
        for (const double g : {1.0, 1e300, std::numeric_limits<double>::infinity()}) {
            std::vector<Vec3> steady;
            integrator->computeSteadyVelocities({Vec3(g, 0, 0), Vec3(1.0, -2.0, 0.5)}, steady);
            probes[platform].push_back(steady);
            EXPECT_EQ(steady[1], probes[platform][0][1]) << platform << ": the fixed particle's force " << g;
            EXPECT_EQ(steady[0], Vec3()) << platform;
        }
        context.setParameter("g", std::nan(""));
        context.setParameter("fx", std::nan(""));
        try {
            integrator->step(1);
        } catch (const OpenMM::OpenMMException& e) {
            refusals[platform] = e.what();
        }
    }
    for (std::size_t k = 0; k < probes["Reference"].size(); k++)
        EXPECT_LT(relativeDifference(flat(probes["OpenCL"][k]), flat(probes["Reference"][k])), 1e-11) << k;
    for (const std::string platform : {"Reference", "OpenCL"})
        EXPECT_NE(refusals[platform].find("the force on particle 1 is not finite"), std::string::npos) << platform << ": " << refusals[platform];
}

TEST(OpenCLMatchesReference, TheQuasiSteadyStepChecksItsStartAsTheHostDoes) {
    REQUIRE_OPENCL();
    std::map<std::string, std::vector<std::string>> messages;
    for (const std::string platform : {"Reference", "OpenCL"}) {
        DrivenBead run(platform, schemes()[3]);
        run.integrator->step(2);
        const Trajectory start = run.state();
        std::vector<Vec3> velocities = start.velocities, positions = start.positions;
        velocities[1][0] = std::nan("");
        run.context->setVelocities(velocities);
        messages[platform].push_back(run.refusal());
        run.context->setVelocities(start.velocities);
        positions[1][2] = std::nan("");
        run.context->setPositions(positions);
        messages[platform].push_back(run.refusal());
        run.context->setPositions(start.positions);
        EXPECT_TRUE(identical(run.state(), start)) << platform;
    }
    for (std::size_t k = 0; k < 2; k++) {
        EXPECT_NE(messages["OpenCL"][k].find("became unstable"), std::string::npos) << messages["OpenCL"][k];
        EXPECT_EQ(wordsOf(messages["OpenCL"][k]), wordsOf(messages["Reference"][k])) << messages["OpenCL"][k] << "\n" << messages["Reference"][k];
    }
}

TEST(OpenCLMatchesReference, LeavingTheQuasiSteadySchemeDrawsTheSameFluidAndVelocitiesAsReference) {
    REQUIRE_OPENCL();
    Trajectory after[2];
    int n = 0;
    for (const std::string platform : {"Reference", "OpenCL"}) {
        ChannelRun run(platform, 298.15, schemes()[3]);
        run.integrator->step(4);
        run.integrator->setFluidScheme("crank-nicolson");
        run.integrator->step(1);
        after[n++] = run.state();
    }
    expectAgreement(after[1], after[0], 1e-9, "steady-stokes, then a crank-nicolson step");
}

TEST(OpenCLMatchesReference, ADeviceWithoutDoublePrecisionOrLongAtomicsIsRefusedNamingWhatItLacks) {
    // PoCL has both; the check itself, on what a device would lack.
    EXPECT_NO_THROW(CommonIntegrateSELMChannelStepKernel::checkDevice("Some GPU", true, true, "single"));
    auto refusal = [](bool doublePrecision, bool longAtomics) {
        try {
            CommonIntegrateSELMChannelStepKernel::checkDevice("Some GPU", doublePrecision, longAtomics, "single");
        } catch (const OpenMM::OpenMMException& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    const std::string noDouble = refusal(false, true);
    EXPECT_NE(noDouble.find("the device 'Some GPU' lacks cl_khr_fp64 (double precision and 64-bit atomics), which the SELM step needs in every "
                            "Precision (asked for: 'single')"), std::string::npos) << noDouble;
    const std::string noAtomics = refusal(true, false);
    EXPECT_NE(noAtomics.find("lacks cl_khr_int64_base_atomics"), std::string::npos) << noAtomics;
    const std::string neither = refusal(false, false);
    EXPECT_NE(neither.find("lacks cl_khr_fp64 and cl_khr_int64_base_atomics"), std::string::npos) << neither;
}
