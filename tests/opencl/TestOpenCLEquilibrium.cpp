// Equilibrium statistics of the device backend on OpenMM's OpenCL platform, scheme by scheme, each against what the
// scheme is known to sample (the host platforms' tests of the same schemes: TestSELMEquilibrium, TestFluidEquipartition,
// TestEquilibriumExactness, TestOverdampedStokes). One run per case with a fixed seed; each quantity is a ratio to its
// theory (mean 1), its standard error from 20 batch means in time; each test checks that the standard error is as
// small as stated (so that it can fail) and the mean within 4 of them.
//   - Trapped beads coupled to the fluctuating fluid (strong drag: drag dt/m = 167): the fluid kinetic energy per
//     divergence-free mode against kT/2; <x^2> against kT/K and <v^2> against kT/m (exact at any stable step for
//     the equilibrium-exact exchanges and Crank-Nicolson); the slab-averaged velocity variance: the mean of u (and of
//     v) over an xy plane, per level, against kT/(rho h^3 Nx Ny). The default schemes in every Precision; the other
//     exact combinations (backward-Euler, the 3- and 6-point kernels, stochastic stresses) in double.
//   - The paper's explicit exchange, whose temperature is off by about drag dt lambda/2: its bead statistics against
//     the CPU kernel's for an independent seed (the same distribution, bias included).
//   - The Euler-Maruyama fluid alone: its kinetic energy against its exact stationary value, the mean over the
//     eigenvalues lambda of -nu P Lf P of kT/2 / (1 - dt lambda/2).
//   - steady-stokes: free particles between soft walls keep the Boltzmann distribution of their heights only with the
//     thermal drift kT div M (the random finite difference).
#include "../core/LinearMaps.h"
#include "../reference/BatchMean.h"
#include "OpenCLTestSupport.h"
#include "selm/ChannelGrid.h"
#include "selm/ChannelTransforms.h"
#include "selm/PressureProjection.h"
#include "selm/StaggeredOperators.h"
#include <SimTKOpenMMRealType.h>
#include <cmath>
#include <cstdio>
#include <gtest/gtest.h>
#include <random>


using namespace SELM;
using namespace SELM::Test;
using OpenMM::Vec3;

namespace {


void expectWithinFourStandardErrors(const std::string& what, const BatchMean& b, double largestStandardError, double theory = 1.0) {
    const double mean = b.mean(), se = b.standardError();
    std::printf("%s = %.4f +- %.4f (theory %.4f)\n", what.c_str(), mean, se, theory);
    EXPECT_LT(se, largestStandardError) << what;
    EXPECT_NEAR(mean, theory, 4 * se) << what << ": standard error " << se;
}

struct Schemes {
    std::string fluid = "crank-nicolson", exchange = "midpoint", kernel = "peskin4", forcing = "spectral";
};

struct TrappedBeadStatistics {
    BatchMean fluid, position, velocity, slab;
};

const Channel beadChannel{8, 8, 6, 1.0};

// 16 beads in traps (centres exact in float: OpenMM's OpenCL platform keeps per-particle parameters in float), 1.5 h or
// more from the walls, coupled with drag dt/m = 167 (drag: 1e6 Da/ps unless given).
TrappedBeadStatistics sampleTrappedBeads(const std::string& platform, const std::map<std::string, std::string>& properties, const Schemes& schemes,
                                         int seed, int steps, double drag = 1e6, double dt = 1.0) {
    const Channel& c = beadChannel;
    const ChannelGrid grid(c.nx, c.ny, c.nz, c.h);
    std::vector<Vec3> centres;
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++)
            centres.push_back(Vec3(2 * i + 0.75, 2 * j + 1.25, (i + j) % 2 ? 2.25 : 3.75));
    const double mass = 6000.0, K = 12000.0, temperature = 298.15, kT = BOLTZ * temperature, rho = 602.2;
    auto system = trappedParticles(c, centres, mass, K);
    auto integrator = waterIntegrator(c, dt, drag, temperature);
    integrator->setFluidScheme(schemes.fluid);
    integrator->setExchangeScheme(schemes.exchange);
    integrator->setKernel(schemes.kernel);
    integrator->setThermalForcing(schemes.forcing);
    integrator->setRandomNumberSeed(seed);
    OpenMM::Context context(*system, *integrator, OpenMM::Platform::getPlatformByName(platform), properties);
    context.setPositions(centres);
    context.setVelocitiesToTemperature(temperature, 3);
    integrator->step(100);  // the fluid starts in equilibrium (drawn by the core), the beads at rest in their traps
    const double perMode = 0.5 * kT * grid.numDivergenceFreeModes();
    const double slabVariance = kT / (rho * grid.cellVolume() * c.nx * c.ny);
    TrappedBeadStatistics s;
    std::vector<double> u, v, w;
    for (int step = 0; step < steps; step++) {
        integrator->step(1);
        const OpenMM::State state = context.getState(OpenMM::State::Positions | OpenMM::State::Velocities);
        double x2 = 0, v2 = 0;
        for (std::size_t p = 0; p < centres.size(); p++) {
            const Vec3 d = state.getPositions()[p] - centres[p], vp = state.getVelocities()[p];
            x2 += d.dot(d);
            v2 += vp.dot(vp);
        }
        s.position.add(x2 / (3 * centres.size()) / (kT / K));
        s.velocity.add(v2 / (3 * centres.size()) / (kT / mass));
        integrator->getFluidVelocity(u, v, w);
        double energy = 0;
        for (const std::vector<double>* f : {&u, &v, &w})
            for (double x : *f)
                energy += x * x;
        energy *= 0.5 * rho * grid.cellVolume();
        if (step == 0) {
            EXPECT_NEAR(integrator->getFluidKineticEnergy(), energy, 1e-12 * energy);
        }
        s.fluid.add(energy / perMode);
        // Plane means of u and v, level by level (faces by column: index (i Ny + j) Nz + k).
        double slabSum = 0;
        for (const std::vector<double>* f : {&u, &v})
            for (int k = 0; k < c.nz; k++) {
                double mean = 0;
                for (int i = 0; i < c.nx; i++)
                    for (int j = 0; j < c.ny; j++)
                        mean += (*f)[grid.index(0, i, j, k)];
                mean /= c.nx * c.ny;
                slabSum += mean * mean / slabVariance;
            }
        s.slab.add(slabSum / (2 * c.nz));
    }
    return s;
}

class DefaultSchemesInEveryPrecision : public ::testing::TestWithParam<std::string> {};

} // namespace

TEST_P(DefaultSchemesInEveryPrecision, FluidModesTrappedBeadsAndSlabMeansSampleGibbsBoltzmann) {
    REQUIRE_OPENCL();
    const std::string precision = GetParam();
    const TrappedBeadStatistics s = sampleTrappedBeads("OpenCL", {{"Precision", precision}}, Schemes(), 5, 6000);
    // Measured on PoCL (the three Precisions alike to the digits shown; the noise is the same): fluid 0.9991 +- 0.0007,
    // <x^2> 0.9929 +- 0.0071, <v^2> 0.9947 +- 0.0038, slab means 0.9873 +- 0.0055 (standard errors). The bounds on the
    // standard errors are about 1.7 times these; the tolerance is 4 standard errors: 0.28%, 2.8%, 1.5% and 2.2%.
    expectWithinFourStandardErrors(precision + ": fluid kinetic energy per mode / (kT/2)", s.fluid, 0.0012);
    expectWithinFourStandardErrors(precision + ": bead <x^2> / (kT/K)", s.position, 0.012);
    expectWithinFourStandardErrors(precision + ": bead <v^2> / (kT/m)", s.velocity, 0.0065);
    expectWithinFourStandardErrors(precision + ": slab-averaged <u^2> / (kT/(rho h^3 Nx Ny))", s.slab, 0.0095);
}

INSTANTIATE_TEST_SUITE_P(Precisions, DefaultSchemesInEveryPrecision, ::testing::Values("single", "mixed", "double"),
                         [](const ::testing::TestParamInfo<std::string>& info) { return info.param; });

TEST(OpenCLEquilibrium, EveryEquilibriumExactCombinationSamplesGibbsBoltzmann) {
    REQUIRE_OPENCL();
    // Backward-Euler with the 3-point kernel and stochastic stresses; midpoint with the 6-point kernel.
    Schemes backwardEuler, sixPoint;
    backwardEuler.exchange = "backward-euler";
    backwardEuler.kernel = "peskin3";
    backwardEuler.forcing = "stochastic-stress";
    sixPoint.kernel = "peskin6";
    for (const auto& [name, schemes] : {std::make_pair(std::string("backward-euler, peskin3, stochastic-stress"), backwardEuler),
                                        std::make_pair(std::string("midpoint, peskin6, spectral"), sixPoint)}) {
        const TrappedBeadStatistics s = sampleTrappedBeads("OpenCL", {{"Precision", "double"}}, schemes, 7, 6000);
        // Standard errors as for the default schemes (the bounds as there).
        expectWithinFourStandardErrors(name + ": fluid kinetic energy per mode / (kT/2)", s.fluid, 0.0012);
        expectWithinFourStandardErrors(name + ": bead <x^2> / (kT/K)", s.position, 0.012);
        expectWithinFourStandardErrors(name + ": bead <v^2> / (kT/m)", s.velocity, 0.0065);
        expectWithinFourStandardErrors(name + ": slab-averaged <u^2> / (kT/(rho h^3 Nx Ny))", s.slab, 0.0095);
    }
}

TEST(OpenCLEquilibrium, TheExplicitExchangeSamplesWhatTheCpuKernelSamples) {
    REQUIRE_OPENCL();
    // At drag dt lambda about 0.3 (lambda about 1/m + (2/3) (3/8)^3/(rho h^3) = 2.2e-4 for these beads) the paper's
    // exchange heats the beads by some 15% (its temperature is off by about drag dt lambda/2): the device's
    // statistics, and the CPU kernel's for another seed, agree within 4 standard errors of their difference.
    Schemes schemes;
    schemes.exchange = "explicit";
    const double drag = 1500.0, dt = 1.0;
    const TrappedBeadStatistics device = sampleTrappedBeads("OpenCL", {{"Precision", "double"}}, schemes, 9, 6000, drag, dt);
    const TrappedBeadStatistics host = sampleTrappedBeads("CPU", {{"Threads", "1"}}, schemes, 19, 6000, drag, dt);
    for (const auto& [what, d, h] : {std::make_tuple("bead <v^2> / (kT/m)", &device.velocity, &host.velocity),
                                     std::make_tuple("fluid kinetic energy per mode / (kT/2)", &device.fluid, &host.fluid)}) {
        const double se = std::sqrt(d->standardError() * d->standardError() + h->standardError() * h->standardError());
        std::printf("explicit exchange, %s: device %.4f +- %.4f, CPU %.4f +- %.4f\n", what, d->mean(), d->standardError(), h->mean(), h->standardError());
        EXPECT_LT(se, 0.02) << what;
        EXPECT_NEAR(d->mean(), h->mean(), 4 * se) << what;
    }
    // The bias is resolved: the explicit exchange is not equilibrium-exact (this test could tell the schemes apart).
    EXPECT_GT(device.velocity.mean(), 1.0 + 4 * device.velocity.standardError());
}

TEST(OpenCLEquilibrium, TheEulerMaruyamaFluidAloneHasItsExactStationaryEnergy) {
    REQUIRE_OPENCL();
    // No coupled particle (one fixed particle, mass 0): the fluid alone at nu dt/h^2 = 0.15.
    const Channel c{8, 8, 6, 1.0};
    const ChannelGrid g(c.nx, c.ny, c.nz, c.h);
    const double dt = 0.15, temperature = 298.15, kT = BOLTZ * temperature;
    auto system = trappedParticles(c, {Vec3(4.0, 4.0, 3.0)}, 0.0, 1.0);
    auto integrator = waterIntegrator(c, dt, 1.0, temperature);
    integrator->setFluidScheme("euler-maruyama");
    integrator->setRandomNumberSeed(3);
    OpenMM::Context context(*system, *integrator, OpenMM::Platform::getPlatformByName("OpenCL"), {{"Precision", "double"}});
    context.setPositions({Vec3(4.0, 4.0, 3.0)});
    // The exact stationary energy per mode: the mean over the divergence-free eigenvalues of -nu P Lf P of
    // 1 / (1 - dt lambda / 2) (TestFluidEquipartition.cpp).
    ChannelTransforms transforms(g);
    PressureProjection projection(transforms);
    const Eigen::MatrixXd P = faceMatrix(g, [&](FaceField& f) { projection.project(f); });
    const Eigen::MatrixXd L = faceMatrix(g, [&](FaceField& f) {
        FaceField out(g);
        StaggeredOperators::applyFaceLaplacian(g, f, 1.0, out);
        f = out;
    });
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(-(602.2 / 602.2) * P * L * P);
    double predicted = 0;
    int modes = 0;
    for (int k = 0; k < eig.eigenvalues().size(); k++)
        if ((P * eig.eigenvectors().col(k)).norm() > 0.5) {
            predicted += 1.0 / (1.0 - 0.5 * dt * eig.eigenvalues()[k]);
            modes++;
        }
    predicted /= modes;
    ASSERT_EQ(modes, (int) g.numDivergenceFreeModes());
    integrator->step(200);
    BatchMean energy;
    for (int s = 0; s < 4000; s++) {
        integrator->step(1);
        energy.add(integrator->getFluidKineticEnergy() / (0.5 * kT * modes));
    }
    // Standard error about 0.3% (the core's test of the host); the scheme's excess is some 50%: it resolves it.
    expectWithinFourStandardErrors("Euler-Maruyama fluid energy per mode / (kT/2)", energy, 0.006, predicted);
    EXPECT_GT(predicted, 1.3);
}

TEST(OpenCLEquilibrium, SteadyStokesKeepsTheHeightDistributionOfFreeParticlesWithTheThermalDrift) {
    REQUIRE_OPENCL();
    // 48 free particles between soft harmonic walls (z < 1.2 and z > Lz - 1.2, 29 kT at the wall): the fraction of
    // time within 2.5 h of either wall against the Boltzmann distribution of the walls (TestOverdampedStokes.cpp).
    const Channel c{8, 8, 8, 1.0};
    const double lz = c.lz(), stiffness = 100.0, inner = 1.2, temperature = 298.15, kT = BOLTZ * temperature;
    auto system = std::make_unique<OpenMM::System>();
    system->setDefaultPeriodicBoxVectors(Vec3(c.lx(), 0, 0), Vec3(0, c.ly(), 0), Vec3(0, 0, lz));
    auto* walls = new OpenMM::CustomExternalForce("0.5*k*(max(0, inner-z)^2 + max(0, z-(lz-inner))^2)");
    walls->addGlobalParameter("k", stiffness);
    walls->addGlobalParameter("inner", inner);
    walls->addGlobalParameter("lz", lz);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    std::vector<Vec3> positions;
    for (int i = 0; i < 48; i++) {
        walls->addParticle(system->addParticle(1.0), {});
        positions.push_back(Vec3(8 * uniform(rng), 8 * uniform(rng), inner + (lz - 2 * inner) * uniform(rng)));
    }
    system->addForce(walls);
    auto integrator = waterIntegrator(c, 80.0, 1.0, temperature);  // Brownian steps of about 0.17 h
    integrator->setFluidScheme("steady-stokes");
    integrator->setRandomNumberSeed(17);
    OpenMM::Context context(*system, *integrator, OpenMM::Platform::getPlatformByName("OpenCL"), {{"Precision", "double"}});
    context.setPositions(positions);
    integrator->step(2000);
    BatchMean nearWall;
    for (int s = 0; s < 30000; s++) {
        integrator->step(1);
        double fraction = 0;
        const OpenMM::State state = context.getState(OpenMM::State::Positions);  // the positions live in it
        for (const Vec3& r : state.getPositions())
            fraction += (r[2] < 2.5 || r[2] > lz - 2.5) / 48.0;
        nearWall.add(fraction);
    }
    double inside = 0, all = 0;
    for (double z = 0.0005; z < lz; z += 0.001) {
        const double below = std::max(0.0, inner - z), above = std::max(0.0, z - (lz - inner));
        const double weight = std::exp(-0.5 * stiffness * (below * below + above * above) / kT);
        all += weight;
        inside += (z < 2.5 || z > lz - 2.5) ? weight : 0.0;
    }
    // Standard error below 1% (the host's test); without the drift the host's plain Euler step exceeds it by many.
    expectWithinFourStandardErrors("steady-stokes: fraction of time within 2.5 h of a wall", nearWall, 0.01, inside / all);
}
