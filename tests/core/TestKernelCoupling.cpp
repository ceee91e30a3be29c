// The Peskin kernel and the coupling operators Gamma (interpolation) and Lambda (spreading), Eqs. (9)-(10).
#include "RandomFields.h"
#include "selm/KernelCoupling.h"
#include "selm/SchemeNames.h"
#include <gtest/gtest.h>
#include <cmath>
#include <limits>
#include "selm/Error.h"
#include <random>

using namespace SELM;
using OpenMM::Vec3;

TEST(PeskinKernel, MomentsHoldEverywhere) {
    // Sum 1, first moment 0, constant sum of squares; the 6-point kernel also has second moment K and third 0.
    const double K6 = 59.0 / 60.0 - std::sqrt(29.0) / 20.0;
    struct Case {
        PeskinKernel::Type type;
        int width;
        double sumSquares;
    };
    for (const Case& c : {Case{PeskinKernel::Type::ThreePoint, 3, 0.5}, Case{PeskinKernel::Type::FourPoint, 4, 3.0 / 8.0},
                          Case{PeskinKernel::Type::SixPoint, 6, -1.0}}) {
        PeskinKernel kernel(c.type);
        ASSERT_EQ(kernel.width(), c.width);
        double sixPointSquares = -1.0;
        for (double x = -3.0; x <= 3.0; x += 0.0137) {
            int first;
            double w[PeskinKernel::MaxWidth];
            kernel.weights(x, first, w);
            double m0 = 0, m1 = 0, m2 = 0, m3 = 0, sq = 0;
            for (int m = 0; m < kernel.width(); m++) {
                const double r = x - (first + m);
                EXPECT_GE(w[m], -1e-15);
                EXPECT_NEAR(w[m], kernel.phi(r), 1e-14);
                m0 += w[m];
                m1 += w[m] * r;
                m2 += w[m] * r * r;
                m3 += w[m] * r * r * r;
                sq += w[m] * w[m];
            }
            EXPECT_NEAR(m0, 1.0, 1e-14) << kernel.name();
            EXPECT_NEAR(m1, 0.0, 1e-14) << kernel.name();
            if (c.sumSquares > 0) {
                EXPECT_NEAR(sq, c.sumSquares, 1e-14) << kernel.name();
            } else {
                if (sixPointSquares < 0)
                    sixPointSquares = sq;
                EXPECT_NEAR(sq, sixPointSquares, 1e-13) << kernel.name();
                EXPECT_NEAR(m2, K6, 1e-13);
                EXPECT_NEAR(m3, 0.0, 1e-13);
            }
        }
        EXPECT_EQ(kernel.phi(0.5 * c.width), 0.0);
        EXPECT_EQ(kernels().parse(kernel.name()), c.type);
    }
}

TEST(KernelCoupling, SpreadingIsTheAdjointOfInterpolation) {
    for (PeskinKernel::Type type : {PeskinKernel::Type::ThreePoint, PeskinKernel::Type::FourPoint, PeskinKernel::Type::SixPoint}) {
    const ChannelGrid g(8, 7, 5, 0.9);
    KernelCoupling coupling(g, PeskinKernel(type));
    // Particles in the bulk, next to both walls (0.1 h) and across the periodic boundaries.
    std::vector<Vec3> X = {Vec3(3.3, 2.1, 2.2), Vec3(0.05, 6.2, 0.09), Vec3(7.1, 0.01, 4.41), Vec3(-1.3, 13.0, 1.0)};
    coupling.locate(X);
    std::mt19937 rng(11);
    const FaceField u = SELM::Test::randomFaceField(g, rng);
    FaceField spread(g);
    const std::vector<Vec3> F = SELM::Test::randomVectors(X.size(), rng);
    coupling.spread(F, spread);
    std::vector<Vec3> Gu;
    coupling.interpolate(u, Gu);
    // <Lambda F, u> in the finite-volume inner product h^3 sum_f equals F . Gamma u.
    const double lhs = g.cellVolume() * dot(spread, u);
    double rhs = 0;
    for (std::size_t p = 0; p < X.size(); p++)
        rhs += F[p].dot(Gu[p]);
    EXPECT_NEAR(lhs, rhs, 1e-13 * std::abs(rhs)) << kernels().name(type);
    }
}

TEST(KernelCoupling, WallRenormalisationKeepsUnitWeightAndInterpolatesConstantsExactly) {
    for (PeskinKernel::Type type : {PeskinKernel::Type::ThreePoint, PeskinKernel::Type::FourPoint, PeskinKernel::Type::SixPoint}) {
    const ChannelGrid g(8, 8, 4, 1.0);
    KernelCoupling coupling(g, PeskinKernel(type));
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
    if (type == PeskinKernel::Type::FourPoint) {
        // Away from the walls the weights are the unrenormalised kernel: sum w^2 = (3/8)^3.
        EXPECT_NEAR(coupling.sumSquaredWeights(2, 0), std::pow(3.0 / 8.0, 3), 1e-14);
    }
    }
}

// Gamma and Lambda against their definition, face by face (periodic images in x and y, the z weights of each
// component renormalised over its points inside the channel), for beads in the bulk and at every distance from
// both walls. The coupling pads stencils cut by a wall to the full width and takes a vectorised path for the
// 4-point kernel; this checks both against the plain sum.
TEST(KernelCoupling, InterpolationAndSpreadingMatchTheirDefinitionAtEveryWallDistance) {
    const Parallel twoThreads(2);  // the spreading by blocks of rows as well as the serial one
    for (const Parallel* parallel : {&Parallel::serial(), &twoThreads})
    for (PeskinKernel::Type type : {PeskinKernel::Type::ThreePoint, PeskinKernel::Type::FourPoint, PeskinKernel::Type::SixPoint}) {
        const PeskinKernel kernel(type);
        const ChannelGrid g(9, 7, 10, 0.8);
        const double Lx = g.nx * g.h, Ly = g.ny * g.h, Lz = g.nz * g.h;
        std::mt19937 rng(5);
        std::uniform_real_distribution<double> uniform(0, 1);
        std::vector<Vec3> X;
        for (double z : {0.02, 0.4, 0.9, 1.3, 1.7, 2.2, 2.9, 3.6, 5.0})
            for (double zz : {z * g.h, Lz - z * g.h})
                X.push_back(Vec3(Lx * (2 * uniform(rng) - 0.5), Ly * uniform(rng), zz));
        KernelCoupling coupling(g, kernel, *parallel);
        coupling.locate(X);
        const FaceField u = SELM::Test::randomFaceField(g, rng);
        const std::vector<Vec3> F = SELM::Test::randomVectors(X.size(), rng);
        std::vector<Vec3> Gu;
        coupling.interpolate(u, Gu);
        FaceField spread(g);
        coupling.spread(F, spread);
        FaceField expectedSpread(g);
        auto periodicPhi = [&](double d, double period) {
            d -= period * std::round(d / period);
            return kernel.phi(d / g.h);
        };
        for (std::size_t p = 0; p < X.size(); p++)
            for (int c = 0; c < 3; c++) {
                // Face positions of component c: u at (i, j+1/2, k+1/2) h, v at (i+1/2, j, k+1/2) h, w at (i+1/2, j+1/2, k+1) h.
                const double ox = (c == 0 ? 0.0 : 0.5), oy = (c == 1 ? 0.0 : 0.5), oz = (c == 2 ? 1.0 : 0.5);
                const int len = g.columnLength(c);
                double zNorm = 0.0;
                for (int k = 0; k < len; k++)
                    zNorm += kernel.phi(X[p][2] / g.h - (k + oz));
                double expected = 0.0;
                for (int i = 0; i < g.nx; i++)
                    for (int j = 0; j < g.ny; j++)
                        for (int k = 0; k < len; k++) {
                            const double w = periodicPhi(X[p][0] - (i + ox) * g.h, Lx) * periodicPhi(X[p][1] - (j + oy) * g.h, Ly) *
                                             kernel.phi(X[p][2] / g.h - (k + oz)) / zNorm;
                            const std::size_t f = g.index(c, i, j, k);
                            expected += w * u[c][f];
                            expectedSpread[c][f] += w * F[p][c] / g.cellVolume();
                        }
                EXPECT_NEAR(Gu[p][c], expected, 1e-13) << kernel.name() << " particle " << p << " component " << c;
            }
        for (int c = 0; c < 3; c++)
            for (std::size_t f = 0; f < spread[c].size(); f++)
                ASSERT_NEAR(spread[c][f], expectedSpread[c][f], 1e-12) << kernel.name() << " component " << c << " face " << f;
    }
}

// Threads: each spreading thread owns a block of x rows and adds its particles' shares in the serial (column) order,
// and each interpolating thread writes its own particles, so every thread count gives the serial result bit for bit,
// in particle order and in column order, adding and overwriting (dense random beads, so that kernels overlap the
// blocks' borders, on a grid whose x extent the threads do not divide evenly and on one with fewer x rows than
// threads, for all three kernels).
TEST(KernelCoupling, ThreadsGiveTheSerialResultBitForBit) {
    for (const ChannelGrid& g : {ChannelGrid(13, 6, 9, 0.7), ChannelGrid(3, 5, 8, 0.9)}) {  // the second: fewer x rows than threads
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> uniform(0, 1);
    std::vector<Vec3> X(300);
    for (Vec3& r : X)
        r = Vec3(g.nx * g.h * uniform(rng), g.ny * g.h * uniform(rng), g.nz * g.h * (0.01 + 0.98 * uniform(rng)));
    const FaceField u = SELM::Test::randomFaceField(g, rng);
    const std::vector<Vec3> F = SELM::Test::randomVectors(X.size(), rng);
    for (PeskinKernel::Type type : {PeskinKernel::Type::ThreePoint, PeskinKernel::Type::FourPoint, PeskinKernel::Type::SixPoint}) {
        struct Result {
            std::vector<Vec3> interpolated, interpolatedInColumnOrder;
            FaceField spread, spreadInColumnOrder;
        };
        auto run = [&](int threads) {
            const Parallel parallel(threads);
            KernelCoupling coupling(g, PeskinKernel(type), parallel);
            coupling.locate(X);
            Result r;
            coupling.interpolate(u, r.interpolated);
            coupling.interpolateInColumnOrder(u, r.interpolatedInColumnOrder);
            r.spread = u;  // adds to what is there
            coupling.spread(F, r.spread);
            std::vector<Vec3> rankedForce(F.size());
            for (std::size_t n = 0; n < F.size(); n++)
                rankedForce[n] = F[coupling.columnOrder()[n]];
            r.spreadInColumnOrder = u;  // overwritten
            coupling.spreadInColumnOrder(rankedForce, r.spreadInColumnOrder, KernelCoupling::Accumulate::Overwrite);
            return r;
        };
        const Result serial = run(1);
        // Overwriting is adding to zero, and the column order is the particle order permuted.
        FaceField fromZero(g);
        {
            KernelCoupling coupling(g, PeskinKernel(type));
            coupling.locate(X);
            coupling.spread(F, fromZero);
            for (std::size_t n = 0; n < X.size(); n++)
                ASSERT_EQ(serial.interpolatedInColumnOrder[n], serial.interpolated[coupling.columnOrder()[n]]);
        }
        for (int c = 0; c < 3; c++)
            ASSERT_EQ(serial.spreadInColumnOrder[c], fromZero[c]);
        for (int threads : {2, 3, 5}) {
            const Result r = run(threads);
            for (std::size_t p = 0; p < X.size(); p++) {
                ASSERT_EQ(r.interpolated[p], serial.interpolated[p]) << threads << " threads, particle " << p;
                ASSERT_EQ(r.interpolatedInColumnOrder[p], serial.interpolatedInColumnOrder[p]) << threads << " threads, rank " << p;
            }
            for (int c = 0; c < 3; c++) {
                ASSERT_EQ(r.spread[c], serial.spread[c]) << threads << " threads, component " << c;
                ASSERT_EQ(r.spreadInColumnOrder[c], serial.spreadInColumnOrder[c]) << threads << " threads, component " << c;
            }
        }
    }
    }
}

// Every stencil index comes from a position: a non-finite or far-out one is refused before any index is formed (on
// one thread and on a team, for every kernel), the coupling is left with no particle located, and the next good
// configuration is located as usual.
TEST(KernelCoupling, PositionsThatWouldGiveIndicesOffTheGridAreRefused) {
    const ChannelGrid g(8, 8, 6, 1.0);
    const double inf = std::numeric_limits<double>::infinity(), nan = std::nan("");
    const std::vector<Vec3> bad = {Vec3(nan, 4, 3), Vec3(4, nan, 3), Vec3(4, 4, nan), Vec3(inf, 4, 3), Vec3(4, -inf, 3), Vec3(4, 4, inf),
                                   Vec3(4, 4, -0.3), Vec3(4, 4, 6.3), Vec3(4, 4, -1e300)};
    for (int threads : {1, 2})
        for (PeskinKernel::Type type : {PeskinKernel::Type::ThreePoint, PeskinKernel::Type::FourPoint, PeskinKernel::Type::SixPoint}) {
            const Parallel parallel(threads);
            KernelCoupling coupling(g, PeskinKernel(type), parallel);
            for (const Vec3& r : bad) {
                std::vector<Vec3> X = {Vec3(2, 2, 2), Vec3(5, 5, 3), r, Vec3(3, 6, 4)};
                try {
                    coupling.locate(X);
                    ADD_FAILURE() << "accepted " << r;
                } catch (const SELM::Error& e) {
                    EXPECT_NE(std::string(e.what()).find("coupled particle 2"), std::string::npos) << e.what();
                }
                EXPECT_EQ(coupling.numParticles(), 0u);
            }
            // Just inside the index-safe range (beyond the channel, which ChannelDynamics refuses on its own) and
            // periodic images far away (whose wrapped coordinate lies in the box however inexact) are located, with
            // weights that still sum to one in every column.
            coupling.locate({Vec3(-1e6, 4, 3), Vec3(1e300, -1e300, 3), Vec3(4, 4, -0.24), Vec3(4, 4, 6.24)});
            ASSERT_EQ(coupling.numParticles(), 4u);
            FaceField one(g);
            for (int c = 0; c < 3; c++)
                std::fill(one[c].begin(), one[c].end(), 1.0);
            std::vector<Vec3> interpolated;
            coupling.interpolate(one, interpolated);
            for (const Vec3& v : interpolated)
                for (int c = 0; c < 3; c++)
                    EXPECT_NEAR(v[c], 1.0, 1e-12);
        }
}

TEST(PeskinKernel, CoordinatesWithoutAWellDefinedFirstPointAreRefused) {
    for (PeskinKernel::Type type : {PeskinKernel::Type::ThreePoint, PeskinKernel::Type::FourPoint, PeskinKernel::Type::SixPoint}) {
        const PeskinKernel kernel(type);
        int first;
        double w[PeskinKernel::MaxWidth];
        for (double x : {std::nan(""), std::numeric_limits<double>::infinity(), -1e300, 2.0 * PeskinKernel::MaxCoordinate})
            EXPECT_THROW(kernel.weights(x, first, w), SELM::Error) << kernel.name() << " " << x;
        EXPECT_TRUE(std::isnan(kernel.phi(std::nan("")))) << kernel.name();
        kernel.weights(-PeskinKernel::MaxCoordinate, first, w);
        EXPECT_EQ(first, -(1 << 30) - (type == PeskinKernel::Type::SixPoint ? 2 : 1));
    }
}
