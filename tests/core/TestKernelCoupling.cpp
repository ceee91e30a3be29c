// The Peskin kernel and the coupling operators Gamma (interpolation) and Lambda (spreading), Eqs. (9)-(10).
#include "selm/KernelCoupling.h"
#include <gtest/gtest.h>
#include <random>

using namespace SELM;
using OpenMM::Vec3;

TEST(PeskinKernel, FourPointMomentsHoldEverywhere) {
    PeskinKernel kernel;
    for (double x = -3.0; x <= 3.0; x += 0.0137) {
        int first;
        double w[PeskinKernel::MaxWidth];
        kernel.weights(x, first, w);
        double sum = 0, sumSq = 0, first1 = 0;
        for (int m = 0; m < kernel.width(); m++) {
            sum += w[m];
            sumSq += w[m] * w[m];
            first1 += w[m] * (x - (first + m));
        }
        EXPECT_NEAR(sum, 1.0, 1e-14);
        EXPECT_NEAR(sumSq, 3.0 / 8.0, 1e-14);
        EXPECT_NEAR(first1, 0.0, 1e-14);
    }
}

TEST(KernelCoupling, SpreadingIsTheAdjointOfInterpolation) {
    const ChannelGrid g(8, 7, 5, 0.9);
    KernelCoupling coupling(g, PeskinKernel());
    // Particles in the bulk, next to both walls (0.1 h) and across the periodic boundaries.
    std::vector<Vec3> X = {Vec3(3.3, 2.1, 2.2), Vec3(0.05, 6.2, 0.09), Vec3(7.1, 0.01, 4.41), Vec3(-1.3, 13.0, 1.0)};
    coupling.locate(X);
    std::mt19937 rng(11);
    std::normal_distribution<double> normal;
    FaceField u(g), spread(g);
    for (int c = 0; c < 3; c++)
        for (double& x : u[c])
            x = normal(rng);
    std::vector<Vec3> F(X.size());
    for (Vec3& f : F)
        f = Vec3(normal(rng), normal(rng), normal(rng));
    coupling.spread(F, spread);
    std::vector<Vec3> Gu;
    coupling.interpolate(u, Gu);
    // <Lambda F, u> in the finite-volume inner product h^3 sum_f equals F . Gamma u.
    const double lhs = g.cellVolume() * dot(spread, u);
    double rhs = 0;
    for (std::size_t p = 0; p < X.size(); p++)
        rhs += F[p].dot(Gu[p]);
    EXPECT_NEAR(lhs, rhs, 1e-13 * std::abs(rhs));
}

TEST(KernelCoupling, WallRenormalisationKeepsUnitWeightAndInterpolatesConstantsExactly) {
    const ChannelGrid g(8, 8, 4, 1.0);
    KernelCoupling coupling(g, PeskinKernel());
    std::vector<Vec3> X = {Vec3(2.5, 3.5, 0.1), Vec3(4.0, 4.0, 3.9), Vec3(1.0, 1.0, 2.0)};
    coupling.locate(X);
    FaceField ones(g);
    for (int c = 0; c < 3; c++)
        std::fill(ones[c].begin(), ones[c].end(), 1.0);
    std::vector<Vec3> out;
    coupling.interpolate(ones, out);
    for (const Vec3& v : out)
        for (int c = 0; c < 3; c++)
            EXPECT_NEAR(v[c], 1.0, 1e-14);
    // Spreading a unit force puts exactly that force into the channel (momentum is conserved).
    FaceField f(g);
    coupling.spread({Vec3(1, 2, 3), Vec3(0, 0, 0), Vec3(0, 0, 0)}, f);
    for (int c = 0; c < 3; c++) {
        double total = 0;
        for (double x : f[c])
            total += x * g.cellVolume();
        EXPECT_NEAR(total, c + 1.0, 1e-13);
    }
    // Away from the walls the weights are the unrenormalised kernel: sum w^2 = (3/8)^3.
    EXPECT_NEAR(coupling.sumSquaredWeights(2, 0), std::pow(3.0 / 8.0, 3), 1e-14);
}
