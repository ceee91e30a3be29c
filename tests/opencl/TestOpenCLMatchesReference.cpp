// The OpenCL kernel (the whole step on the device) against the Reference kernel: the same seed gives the same
// trajectory to round-off, deterministic or noisy (the random numbers are the core's counter-based streams), in
// double precision, and to single precision's round-off in mixed and single (OpenMM's posq and velm in float);
// equilibrium statistics in every Precision; runs on OpenCL are bit-identical (fixed-point spreading); checkpoints
// continue bit-identically; what the OpenCL kernel lacks is refused at Context creation.
#include "../reference/SELMTestSystems.h"
#include "OpenCLSELMKernels.h"
#include <cmath>
#include <gtest/gtest.h>
#include <iostream>
#include <map>
#include <sstream>

extern "C" void registerSELMOpenCLKernelFactories();

using namespace SELM;
using namespace SELM::Test;
using OpenMM::Vec3;

namespace {

const Channel channel{12, 10, 8, 1.0};

// Whether OpenMM has an OpenCL platform here (an OpenCL driver is installed); registers the SELM kernels.
bool openclAvailable() {
    loadPlugins();
    static const bool available = [] {
        registerSELMOpenCLKernelFactories();
        try {
            OpenMM::Platform::getPlatformByName("OpenCL");
            return true;
        } catch (const OpenMM::OpenMMException&) {
            return false;
        }
    }();
    return available;
}

#define REQUIRE_OPENCL()                                                                                                \
    if (!openclAvailable())                                                                                            \
    GTEST_SKIP() << "OpenMM has no OpenCL platform on this machine (no OpenCL driver: apt-get install pocl-opencl-icd)"

std::map<std::string, std::string> properties(const std::string& platform, const std::string& precision = "double") {
    if (platform == "OpenCL")
        return {{"Precision", precision}};
    return {};
}

struct Trajectory {
    std::vector<Vec3> positions, velocities, averaged;
    std::vector<double> u, v, w;
    int iterations;
};

struct ChannelRun {
    std::vector<Vec3> centres;
    std::unique_ptr<OpenMM::System> system;
    std::unique_ptr<SELMChannelIntegrator> integrator;
    std::unique_ptr<OpenMM::Context> context;
    // crossBoundary: one particle starts at x < 0 (the kernel's stencils wrap periodically).
    ChannelRun(const std::string& platform, double temperature, double tolerance = 1e-12, bool crossBoundary = true,
               const std::string& precision = "double") {
        for (int i = 0; i < 12; i++)
            // Overlapping kernels. OpenMM's OpenCL platform keeps per-particle force parameters in single precision: trap
            // centres exact in float keep the forces the same as on Reference.
            centres.push_back(Vec3(1.0 + 0.875 * i, 2.0 + 0.5625 * (i % 5), 1.5 + 0.375 * (i % 7)));
        system = trappedParticles(channel, centres, 3000.0, 400.0);
        system->setParticleMass(5, 0.0);  // one fixed particle
        integrator = waterIntegrator(channel, 0.5, 3e4, temperature);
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
    Trajectory state() {
        Trajectory t;
        const OpenMM::State s = context->getState(OpenMM::State::Positions | OpenMM::State::Velocities);
        t.positions = s.getPositions();
        t.velocities = s.getVelocities();
        integrator->getFluidVelocity(t.u, t.v, t.w);
        integrator->getStepAveragedVelocities(t.averaged);
        t.iterations = integrator->getLastExchangeIterations();
        return t;
    }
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

void expectAgreement(const Trajectory& a, const Trajectory& reference, double tolerance) {
    std::cout << "largest relative differences: positions " << relativeDifference(flat(a.positions), flat(reference.positions)) << ", velocities "
              << relativeDifference(flat(a.velocities), flat(reference.velocities)) << ", fluid u " << relativeDifference(a.u, reference.u) << ", w "
              << relativeDifference(a.w, reference.w) << std::endl;
    EXPECT_LT(relativeDifference(flat(a.positions), flat(reference.positions)), tolerance);
    EXPECT_LT(relativeDifference(flat(a.velocities), flat(reference.velocities)), tolerance);
    EXPECT_LT(relativeDifference(flat(a.averaged), flat(reference.averaged)), tolerance);
    EXPECT_LT(relativeDifference(a.u, reference.u), tolerance);
    EXPECT_LT(relativeDifference(a.v, reference.v), tolerance);
    EXPECT_LT(relativeDifference(a.w, reference.w), tolerance);
}

std::string creationError(SELMChannelIntegrator& integrator, const std::string& precision = "double") {
    auto system = trappedParticles(channel, {Vec3(5, 5, 4)}, 3000.0, 400.0);
    try {
        OpenMM::Context context(*system, integrator, OpenMM::Platform::getPlatformByName("OpenCL"), properties("OpenCL", precision));
    } catch (const OpenMM::OpenMMException& e) {
        return e.what();
    }
    return "";
}

} // namespace

TEST(OpenCLMatchesReference, DeterministicTrajectoriesAgreeOver100Steps) {
    REQUIRE_OPENCL();
    ChannelRun reference("Reference", 0.0), opencl("OpenCL", 0.0);
    reference.integrator->step(100);
    opencl.integrator->step(100);
    const Trajectory r = reference.state(), o = opencl.state();
    expectAgreement(o, r, 1e-9);
    EXPECT_GT(o.iterations, 0);
    EXPECT_EQ(o.positions[5], reference.centres[5] + Vec3(0.1 * std::sin(5.0), 0.1 * std::cos(5.0), 0.05));  // the fixed particle stayed
}

TEST(OpenCLMatchesReference, DeterministicTrajectoriesAgreeOver100StepsInMixedAndSinglePrecision) {
    // OpenMM's posq in float (plus its float correction in mixed), velm in float in single: the SELM step itself
    // stays double, so the trajectory follows Reference to single precision's round-off of positions, velocities and
    // OpenMM's forces (measured: positions 1.1e-8 and 2.0e-7, velocities 2.1e-7 and 1.7e-6, fluid 1.0e-6 and 2.8e-6
    // relative in mixed and single).
    REQUIRE_OPENCL();
    ChannelRun reference("Reference", 0.0);
    reference.integrator->step(100);
    const Trajectory r = reference.state();
    std::map<std::string, double> positionDifference;
    for (const std::string precision : {"mixed", "single"}) {
        ChannelRun opencl("OpenCL", 0.0, 1e-12, true, precision);
        EXPECT_EQ(opencl.context->getPlatform().getPropertyValue(*opencl.context, "Precision"), precision);
        opencl.integrator->step(100);
        const Trajectory o = opencl.state();
        std::cout << "Precision " << precision << ": ";
        expectAgreement(o, r, 1e-4);
        EXPECT_GT(o.iterations, 0);
        positionDifference[precision] = relativeDifference(flat(o.positions), flat(r.positions));
        // The fixed particle stayed where it was set: rounded to float in single; in mixed as OpenMM 7.7's setPositions
        // left it (posq and posqCorrection; measured: to float rounding in some coordinates, better in others). The
        // moving particles' positions carry the correction the step wrote in mixed (none is a float), and are floats
        // in single.
        const Vec3 fixed = reference.centres[5] + Vec3(0.1 * std::sin(5.0), 0.1 * std::cos(5.0), 0.05);
        int floats = 0;
        for (int i = 0; i < 12; i++)
            for (int c = 0; c < 3; c++) {
                if (i == 5 && precision == "single")
                    EXPECT_EQ(o.positions[5][c], (double) (float) fixed[c]);
                else if (i == 5)
                    EXPECT_NEAR(o.positions[5][c], fixed[c], 0.5 * 4.8e-7);  // half a float ulp at 4 to 8 nm
                else
                    floats += (o.positions[i][c] == (double) (float) o.positions[i][c]);
            }
        EXPECT_EQ(floats, precision == "single" ? 33 : 0) << precision;
        // Kinetic energies from OpenMM's velm in its precision.
        const double kinetic = opencl.context->getState(OpenMM::State::Energy).getKineticEnergy();
        const double expected = reference.context->getState(OpenMM::State::Energy).getKineticEnergy();
        EXPECT_NEAR(kinetic, expected, 1e-4 * expected);
    }
    // posq + posqCorrection keeps the positions far closer than float posq does.
    EXPECT_LT(positionDifference["mixed"], 0.2 * positionDifference["single"]);
}

TEST(OpenCLMatchesReference, TrajectoriesAgreeAcrossOpenMMsAtomReordering) {
    // With a cutoff force, OpenMM's OpenCL platform reorders the atoms in its arrays (and wraps their positions into
    // the box) every 250 steps: the kernel's per-particle state and random numbers must follow the atoms.
    REQUIRE_OPENCL();
    // Every particle starts inside the box: once OpenMM has wrapped a particle's position into the box, its OpenCL
    // CustomExternalForce (the traps) sees the wrapped x (Reference sees the unwrapped one).
    ChannelRun reference("Reference", 298.15, 1e-12, false), opencl("OpenCL", 298.15, 1e-12, false);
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
    expectAgreement(opencl.state(), reference.state(), 1e-9);
}

TEST(OpenCLMatchesReference, NoisyTrajectoriesWithTheSameSeedAgreeToRoundOff) {
    REQUIRE_OPENCL();
    ChannelRun reference("Reference", 298.15), opencl("OpenCL", 298.15);
    // The same initial fluid, drawn by the core from the seed.
    EXPECT_EQ(opencl.state().u, reference.state().u);
    reference.integrator->step(100);
    opencl.integrator->step(100);
    expectAgreement(opencl.state(), reference.state(), 1e-9);
}

TEST(OpenCLMatchesReference, RunsWithTheSameSeedAreBitIdentical) {
    REQUIRE_OPENCL();
    ChannelRun a("OpenCL", 298.15, 1e-6), b("OpenCL", 298.15, 1e-6);
    a.integrator->step(20);
    b.integrator->step(20);
    const Trajectory x = a.state(), y = b.state();
    EXPECT_EQ(x.positions, y.positions);
    EXPECT_EQ(x.velocities, y.velocities);
    EXPECT_EQ(x.u, y.u);
    EXPECT_EQ(x.w, y.w);
}

TEST(OpenCLMatchesReference, CheckpointsContinueBitIdentically) {
    REQUIRE_OPENCL();
    ChannelRun run("OpenCL", 298.15, 1e-6);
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

TEST(OpenCLMatchesReference, FluidSettersAndProbeMatchReference) {
    REQUIRE_OPENCL();
    ChannelRun reference("Reference", 0.0), opencl("OpenCL", 0.0);
    std::vector<double> u(channel.nx * channel.ny * channel.nz), v(u.size()), w(channel.nx * channel.ny * (channel.nz - 1));
    for (std::size_t i = 0; i < u.size(); i++) {
        u[i] = std::sin(0.3 * i);
        v[i] = std::cos(0.7 * i);
    }
    for (std::size_t i = 0; i < w.size(); i++)
        w[i] = std::sin(1.1 * i + 0.2);
    for (ChannelRun* r : {&reference, &opencl})
        r->integrator->setFluidVelocity(u, v, w);
    EXPECT_EQ(opencl.state().u, reference.state().u);
    EXPECT_NEAR(opencl.integrator->getFluidKineticEnergy(), reference.integrator->getFluidKineticEnergy(), 1e-12 * reference.integrator->getFluidKineticEnergy());
    std::vector<Vec3> forces(12), steadyR, steadyO;
    for (int i = 0; i < 12; i++)
        forces[i] = Vec3(std::sin(i), 1.0, std::cos(i));
    reference.integrator->computeSteadyVelocities(forces, steadyR);
    opencl.integrator->computeSteadyVelocities(forces, steadyO);
    EXPECT_LT(relativeDifference(flat(steadyO), flat(steadyR)), 1e-12);
}

TEST(OpenCLMatchesReference, WhatTheOpenCLKernelLacksIsRefusedAtContextCreation) {
    REQUIRE_OPENCL();
    const std::string supported = "it runs fluid scheme 'crank-nicolson', exchange scheme 'midpoint', kernel 'peskin4' and thermal forcing 'spectral' (in every Precision)";
    auto expectRefused = [&](SELMChannelIntegrator& integrator, const std::string& lacks, const std::string& precision = "double") {
        const std::string error = creationError(integrator, precision);
        EXPECT_NE(error.find("the OpenCL kernel does not support " + lacks), std::string::npos) << error;
        EXPECT_NE(error.find(supported), std::string::npos) << error;
    };
    auto fresh = [] { return waterIntegrator(channel, 0.5, 3e4, 0.0); };
    {
        auto integrator = fresh();
        integrator->setKernel("peskin6");
        expectRefused(*integrator, "kernel 'peskin6'");
    }
    {
        auto integrator = fresh();
        integrator->setFluidScheme("euler-maruyama");
        integrator->setExchangeScheme("backward-euler");
        expectRefused(*integrator, "fluid scheme 'euler-maruyama' and exchange scheme 'backward-euler'");
    }
    {
        auto integrator = fresh();
        integrator->setThermalForcing("stochastic-stress");
        expectRefused(*integrator, "thermal forcing 'stochastic-stress'");
    }
    {
        // A refusal names what is lacking whatever the Precision.
        auto integrator = fresh();
        integrator->setKernel("peskin3");
        expectRefused(*integrator, "kernel 'peskin3'", "single");
    }
    for (const std::string precision : {"single", "mixed", "double"}) {
        // Every Precision runs the default method.
        auto integrator = fresh();
        EXPECT_EQ(creationError(*integrator, precision), "") << precision;
    }
    {
        // A setting changed after the Context exists is refused at the next step.
        ChannelRun run("OpenCL", 0.0);
        run.integrator->setFluidScheme("steady-stokes");
        try {
            run.integrator->step(1);
            ADD_FAILURE() << "the step ran";
        } catch (const OpenMM::OpenMMException& e) {
            EXPECT_NE(std::string(e.what()).find("does not support fluid scheme 'steady-stokes'"), std::string::npos) << e.what();
        }
    }
}

TEST(OpenCLMatchesReference, ADeviceWithoutDoublePrecisionOrLongAtomicsIsRefusedNamingWhatItLacks) {
    // PoCL has both; the check itself, on what a device would lack.
    using SELM::OpenCLIntegrateSELMChannelStepKernel;
    EXPECT_NO_THROW(OpenCLIntegrateSELMChannelStepKernel::checkDevice("Some GPU", true, true, "single"));
    auto refusal = [](bool doublePrecision, bool longAtomics) {
        try {
            OpenCLIntegrateSELMChannelStepKernel::checkDevice("Some GPU", doublePrecision, longAtomics, "single");
        } catch (const OpenMM::OpenMMException& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    const std::string noDouble = refusal(false, true);
    EXPECT_NE(noDouble.find("the OpenCL device 'Some GPU' lacks the extension cl_khr_fp64, which the OpenCL kernel needs in every Precision "
                            "(asked for: 'single')"), std::string::npos) << noDouble;
    const std::string noAtomics = refusal(true, false);
    EXPECT_NE(noAtomics.find("lacks the extension cl_khr_int64_base_atomics,"), std::string::npos) << noAtomics;
    const std::string neither = refusal(false, false);
    EXPECT_NE(neither.find("lacks the extensions cl_khr_fp64 and cl_khr_int64_base_atomics"), std::string::npos) << neither;
}
