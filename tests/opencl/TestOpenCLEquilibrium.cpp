// Equilibrium statistics of the OpenCL kernel in every Precision OpenMM offers (single, mixed, double): trapped
// beads coupled to the fluctuating fluid, one run per Precision with a fixed seed (5), sampled after each of 6000 steps.
//   - fluid kinetic energy per divergence-free mode against kT/2;
//   - a trapped bead's <x^2> against kT/K and <v^2> against kT/m (strong drag: drag dt/m = 167; the kept velocity
//     and the position are Gibbs-Boltzmann distributed exactly at any stable step, TestSELMEquilibrium.cpp);
//   - the slab-averaged velocity variance: the mean of u (and of v) over an xy plane, per z level, has variance
//     kT/(rho h^3 Nx Ny) (P is the identity on plane-constant horizontal flow, so the Gibbs-Boltzmann covariance
//     kT/(rho h^3) P gives each level exactly that, and the levels are uncorrelated).
// Each quantity is a ratio to its theory (mean 1); its standard error comes from 20 batch means in time. Each
// test checks the standard error is as small as stated (so that it can fail) and the mean within 4 of them.
#include "../reference/SELMTestSystems.h"
#include "selm/ChannelGrid.h"
#include <SimTKOpenMMRealType.h>
#include <cmath>
#include <cstdio>
#include <gtest/gtest.h>

extern "C" void registerSELMOpenCLKernelFactories();

using namespace SELM;
using namespace SELM::Test;
using OpenMM::Vec3;

namespace {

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

struct BatchMean {
    std::vector<double> samples;
    void add(double x) { samples.push_back(x); }
    double mean() const {
        double s = 0;
        for (double x : samples)
            s += x;
        return s / samples.size();
    }
    /** Standard error from 20 batch means (the samples are correlated in time). */
    double standardError() const {
        const int batches = 20;
        const std::size_t perBatch = samples.size() / batches;
        std::vector<double> means(batches, 0.0);
        for (int b = 0; b < batches; b++) {
            for (std::size_t i = 0; i < perBatch; i++)
                means[b] += samples[b * perBatch + i];
            means[b] /= perBatch;
        }
        double m = 0, v = 0;
        for (double x : means)
            m += x / batches;
        for (double x : means)
            v += (x - m) * (x - m) / (batches - 1);
        return std::sqrt(v / batches);
    }
};

class OpenCLEquilibrium : public ::testing::TestWithParam<std::string> {};

void expectWithinFourStandardErrors(const char* what, const BatchMean& b, double largestStandardError) {
    const double mean = b.mean(), se = b.standardError();
    std::printf("Precision %s: %s = %.4f +- %.4f (theory 1)\n", ::testing::TestWithParam<std::string>::GetParam().c_str(), what, mean, se);
    EXPECT_LT(se, largestStandardError) << what;
    EXPECT_NEAR(mean, 1.0, 4 * se) << what << ": standard error " << se;
}

} // namespace

TEST_P(OpenCLEquilibrium, FluidModesTrappedBeadsAndSlabMeansSampleGibbsBoltzmann) {
    if (!openclAvailable())
        GTEST_SKIP() << "OpenMM has no OpenCL platform on this machine (no OpenCL driver: apt-get install pocl-opencl-icd)";
    const std::string precision = GetParam();
    const Channel c{8, 8, 6, 1.0};
    const ChannelGrid grid(c.nx, c.ny, c.nz, c.h);
    // 16 beads, trap centres exact in float (OpenMM's OpenCL platform keeps per-particle parameters in float), 1.5 h
    // or more from the walls.
    std::vector<Vec3> centres;
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++)
            centres.push_back(Vec3(2 * i + 0.75, 2 * j + 1.25, (i + j) % 2 ? 2.25 : 3.75));
    const double mass = 6000.0, K = 12000.0, dt = 1.0, drag = 1e6, temperature = 298.15, kT = BOLTZ * temperature, rho = 602.2;
    auto system = trappedParticles(c, centres, mass, K);
    auto integrator = waterIntegrator(c, dt, drag, temperature);
    integrator->setRandomNumberSeed(5);
    OpenMM::Context context(*system, *integrator, OpenMM::Platform::getPlatformByName("OpenCL"), {{"Precision", precision}});
    ASSERT_EQ(context.getPlatform().getPropertyValue(context, "Precision"), precision);
    context.setPositions(centres);
    context.setVelocitiesToTemperature(temperature, 3);
    integrator->step(100);  // the fluid starts in equilibrium (drawn by the core), the beads at rest in their traps
    const double perMode = 0.5 * kT * grid.numDivergenceFreeModes();
    const double slabVariance = kT / (rho * grid.cellVolume() * c.nx * c.ny);
    BatchMean fluid, position, velocity, slab;
    std::vector<double> u, v, w;
    const int steps = 6000;
    for (int s = 0; s < steps; s++) {
        integrator->step(1);
        const OpenMM::State state = context.getState(OpenMM::State::Positions | OpenMM::State::Velocities);
        double x2 = 0, v2 = 0;
        for (std::size_t p = 0; p < centres.size(); p++) {
            const Vec3 d = state.getPositions()[p] - centres[p], vp = state.getVelocities()[p];
            x2 += d.dot(d);
            v2 += vp.dot(vp);
        }
        position.add(x2 / (3 * centres.size()) / (kT / K));
        velocity.add(v2 / (3 * centres.size()) / (kT / mass));
        integrator->getFluidVelocity(u, v, w);
        double energy = 0;
        for (const std::vector<double>* f : {&u, &v, &w})
            for (double x : *f)
                energy += x * x;
        energy *= 0.5 * rho * grid.cellVolume();
        if (s == 0) {
            ASSERT_NEAR(integrator->getFluidKineticEnergy(), energy, 1e-12 * energy);
        }
        fluid.add(energy / perMode);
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
        slab.add(slabSum / (2 * c.nz));
    }
    // Measured on PoCL (the three Precisions alike to the digits shown; the noise is the same): fluid 0.9991 +- 0.0007,
    // <x^2> 0.9929 +- 0.0071, <v^2> 0.9947 +- 0.0038, slab means 0.9873 +- 0.0055 (standard errors). The bounds on the
    // standard errors are about 1.7 times these; the tolerance is 4 standard errors: 0.28%, 2.8%, 1.5% and 2.2%.
    expectWithinFourStandardErrors("fluid kinetic energy per mode / (kT/2)", fluid, 0.0012);
    expectWithinFourStandardErrors("bead <x^2> / (kT/K)", position, 0.012);
    expectWithinFourStandardErrors("bead <v^2> / (kT/m)", velocity, 0.0065);
    expectWithinFourStandardErrors("slab-averaged <u^2> / (kT/(rho h^3 Nx Ny))", slab, 0.0095);
}

INSTANTIATE_TEST_SUITE_P(Precisions, OpenCLEquilibrium, ::testing::Values("single", "mixed", "double"),
                         [](const ::testing::TestParamInfo<std::string>& info) { return info.param; });
