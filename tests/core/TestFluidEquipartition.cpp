// Sampled fluid equipartition: the kinetic energy per divergence-free mode against kT/2 (Crank-Nicolson,
// any dt) and against the exact stationary value of the paper's Euler-Maruyama step.
#include "LinearMaps.h"
#include "selm/HostChannelDynamics.h"
#include "selm/StaggeredOperators.h"
#include <gtest/gtest.h>

using namespace SELM;
using namespace SELM::Test;

namespace {

ChannelParameters fluidOnly(FluidSchemeType scheme, double nuDtOverH2) {
    ChannelParameters p;
    p.grid = ChannelGrid(8, 8, 6, 1.0);
    p.timeStep = nuDtOverH2 * p.grid.h * p.grid.h / p.kinematicViscosity();
    p.drag = 1.0;
    p.fluidScheme = scheme;
    return p;
}

struct Estimate {
    double mean, standardError;
};

// Mean fluid kinetic energy per mode in units of kT/2, with a batch-means standard error.
Estimate sampleEquipartition(const ChannelParameters& p, int steps, int seed) {
    HostChannelDynamics dynamics(p, {}, seed);
    std::vector<OpenMM::Vec3> none;
    const double perMode = 0.5 * p.kT() * p.grid.numDivergenceFreeModes();
    for (int s = 0; s < 200; s++)
        dynamics.step(none, none, none);
    const int batches = 20, perBatch = steps / batches;
    std::vector<double> means(batches, 0.0);
    for (int b = 0; b < batches; b++) {
        for (int s = 0; s < perBatch; s++) {
            dynamics.step(none, none, none);
            means[b] += dynamics.fluidKineticEnergy() / perMode / perBatch;
        }
    }
    double m = 0, v = 0;
    for (double x : means)
        m += x / batches;
    for (double x : means)
        v += (x - m) * (x - m) / (batches - 1);
    return {m, std::sqrt(v / batches)};
}

} // namespace

TEST(FluidEquipartition, CrankNicolsonStokesGivesKTOverTwoPerModeAtAnyStep) {
    for (double nuDtOverH2 : {0.15, 10.0}) {
        const Estimate e = sampleEquipartition(fluidOnly(FluidSchemeType::CrankNicolsonStokes, nuDtOverH2), 4000, 3);
        // Standard error about 0.3%; tolerance 4 standard errors.
        EXPECT_LT(e.standardError, 0.006);
        EXPECT_NEAR(e.mean, 1.0, 4 * e.standardError) << "nu dt/h^2 = " << nuDtOverH2 << ", SE " << e.standardError;
    }
}

TEST(FluidEquipartition, EulerMaruyamaGivesItsExactStationaryEnergy) {
    const ChannelParameters p = fluidOnly(FluidSchemeType::EulerMaruyama, 0.15);
    const ChannelGrid& g = p.grid;
    // Exact stationary energy per mode: the mean over the eigenvalues lambda of -nu P Lf P (divergence-free
    // modes) of 1 / (1 - dt lambda / 2).
    ChannelTransforms transforms(g);
    PressureProjection projection(transforms);
    const Eigen::MatrixXd P = faceMatrix(g, [&](FaceField& f) { projection.project(f); });
    const Eigen::MatrixXd L = faceMatrix(g, [&](FaceField& f) {
        FaceField out(g);
        StaggeredOperators::applyFaceLaplacian(g, f, 1.0, out);
        f = out;
    });
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(-p.kinematicViscosity() * P * L * P);
    double predicted = 0;
    int modes = 0;
    for (int k = 0; k < eig.eigenvalues().size(); k++)
        if ((P * eig.eigenvectors().col(k)).norm() > 0.5) {
            predicted += 1.0 / (1.0 - 0.5 * p.timeStep * eig.eigenvalues()[k]);
            modes++;
        }
    ASSERT_EQ(modes, (int) g.numDivergenceFreeModes());
    predicted /= modes;
    EXPECT_GT(predicted, 2.0);  // more than 100% too hot at the paper's nu dt/h^2 = 0.15
    const Estimate e = sampleEquipartition(p, 4000, 4);
    EXPECT_NEAR(e.mean, predicted, 4 * e.standardError) << "predicted " << predicted << ", SE " << e.standardError;
    EXPECT_LT(e.standardError, 0.01 * predicted);
    std::printf("Euler-Maruyama at nu dt/h^2 = 0.15: energy per mode %.4f +- %.4f kT/2, exact %.4f\n", e.mean, e.standardError, predicted);
}
