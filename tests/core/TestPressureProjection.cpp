// The exact projection P = I - G Lc^+ D (Eq. 28): FFT in x, y and one tridiagonal Neumann solve in z per mode.
#include "LinearMaps.h"
#include "RandomFields.h"
#include "selm/KernelCoupling.h"
#include "selm/PressureProjection.h"
#include "selm/SlipResponse.h"
#include "selm/StaggeredOperators.h"
#include <gtest/gtest.h>
#include <random>

using namespace SELM;
using namespace SELM::Test;

TEST(PressureProjection, IsSymmetricIdempotentAndDivergenceFree) {
    for (const ChannelGrid& g : {ChannelGrid(4, 5, 3, 0.8), ChannelGrid(6, 4, 2, 1.0), ChannelGrid(5, 5, 4, 1.0)}) {
        ChannelTransforms transforms(g);
        PressureProjection projection(transforms);
        const Eigen::MatrixXd P = faceMatrix(g, [&](FaceField& f) { projection.project(f); });
        EXPECT_LT(relativeError(P, P.transpose()), 1e-13);
        EXPECT_LT(relativeError(P * P, P), 1e-13);
        // Its rank is the number of divergence-free modes: every face minus the rank Nx Ny Nz - 1 of D.
        EXPECT_NEAR(P.trace(), (double) g.numDivergenceFreeModes(), 1e-10);
        std::mt19937 rng(3);
        FaceField u = randomFaceField(g, rng);
        projection.project(u);
        CellField div;
        StaggeredOperators::divergence(g, u, div);
        double maxDiv = 0;
        for (double d : div)
            maxDiv = std::max(maxDiv, std::abs(d));
        EXPECT_LT(maxDiv, 1e-13);
    }
}

TEST(PressureProjection, RemovesGradientsAndKeepsDivergenceFreeFields) {
    const ChannelGrid g(6, 5, 4, 1.0);
    ChannelTransforms transforms(g);
    PressureProjection projection(transforms);
    std::mt19937 rng(5);
    std::normal_distribution<double> normal;
    CellField p(g.numCells());
    for (double& x : p)
        x = normal(rng);
    FaceField grad;
    StaggeredOperators::gradient(g, p, grad);
    projection.project(grad);
    EXPECT_LT(maxAbs(grad), 1e-13);
}

TEST(PressureProjection, SolvesThePoissonProblemWithZeroMean) {
    // Odd sizes leave padded lanes in the groups of modes; Nz = 2 is the smallest channel.
    for (const ChannelGrid& g : {ChannelGrid(7, 5, 6, 0.9), ChannelGrid(4, 4, 2, 1.0), ChannelGrid(3, 8, 9, 1.3)}) {
        ChannelTransforms transforms(g);
        PressureProjection projection(transforms);
        std::mt19937 rng(11);
        std::normal_distribution<double> normal;
        CellField rhs(g.numCells());
        double mean = 0.0;
        for (double& x : rhs)
            mean += (x = normal(rng));
        mean /= rhs.size();
        for (double& x : rhs)
            x -= mean;
        CellField p = rhs;
        projection.solvePoisson(p);
        FaceField grad;
        StaggeredOperators::gradient(g, p, grad);
        CellField lcp;
        StaggeredOperators::divergence(g, grad, lcp);
        double err = 0.0, scale = 0.0, pMean = 0.0;
        for (std::size_t i = 0; i < rhs.size(); i++) {
            err = std::max(err, std::abs(lcp[i] - rhs[i]));
            scale = std::max(scale, std::abs(rhs[i]));
            pMean += p[i];
        }
        EXPECT_LT(err, 1e-12 * scale);
        EXPECT_LT(std::abs(pMean / p.size()), 1e-13 * scale);
    }
}

// On a team the projection and the exchange's product run as one region on slabs of x rows and blocks of ky (the
// transforms in their two passes): the same bits as on one thread, for grids with more and with fewer x rows (and ky)
// than threads.
TEST(PressureProjection, ProjectionAndProductOnATeamGiveTheSerialBits) {
    for (const ChannelGrid& g : {ChannelGrid(13, 6, 9, 0.7), ChannelGrid(3, 4, 8, 0.9)}) {
        std::mt19937 rng(5);
        std::uniform_real_distribution<double> uniform(0, 1);
        std::vector<OpenMM::Vec3> X(200);
        for (OpenMM::Vec3& r : X)
            r = OpenMM::Vec3(g.nx * g.h * uniform(rng), g.ny * g.h * uniform(rng), g.nz * g.h * (0.01 + 0.98 * uniform(rng)));
        const FaceField u = randomFaceField(g, rng);
        const std::vector<OpenMM::Vec3> q = randomVectors(X.size(), rng);
        std::vector<double> inverseMass(X.size());
        for (double& m : inverseMass)
            m = 0.5 + uniform(rng);
        struct Result {
            FaceField projected, share;
            std::vector<OpenMM::Vec3> product;
        };
        auto run = [&](int threads) {
            const Parallel parallel(threads);
            ChannelTransforms transforms(g, ChannelTransforms::Planning::Deterministic, parallel);
            PressureProjection projection(transforms, parallel);
            KernelCoupling coupling(g, PeskinKernel(PeskinKernel::Type::FourPoint), parallel);
            coupling.locate(X);
            SlipResponse response(coupling, projection, 1.3);
            Result r;
            r.projected = u;
            projection.project(r.projected);
            for (int repeat = 0; repeat < 3; repeat++)  // the regions' scratch reused
                response.applyInColumnOrder(inverseMass, q, r.product, r.share);
            return r;
        };
        const Result serial = run(1);
        for (int threads : {2, 3, 5}) {
            const Result r = run(threads);
            for (int c = 0; c < 3; c++) {
                ASSERT_EQ(r.projected[c], serial.projected[c]) << threads << " threads, component " << c;
                ASSERT_EQ(r.share[c], serial.share[c]) << threads << " threads, component " << c;
            }
            ASSERT_EQ(r.product, serial.product) << threads << " threads";
        }
    }
}
