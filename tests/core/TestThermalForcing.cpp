// The fluid's thermal forcing (Sec. 3.3, Eq. 46): covariance exactly scale^2 (-Lf), wall rows included.
#include "LinearMaps.h"
#include "selm/RandomStream.h"
#include "selm/SchemeNames.h"
#include "selm/SpectralThermalForcing.h"
#include "selm/StaggeredOperators.h"
#include "selm/StochasticStressForcing.h"
#include <cmath>
#include <gtest/gtest.h>

using namespace SELM;
using namespace SELM::Test;

TEST(ThermalForcing, BothGeneratorsTimesTheirTransposeAreMinusFaceLaplacian) {
    // Odd and even sizes in x and y exercise every case of the Hermitian symmetry (self-conjugate
    // modes at k = 0 and k = N/2, conjugate pairs in the planes ky = 0 and ky = Ny/2).
    for (const ChannelGrid& g : {ChannelGrid(4, 6, 3, 1.0), ChannelGrid(5, 4, 2, 0.9), ChannelGrid(5, 7, 4, 1.1), ChannelGrid(6, 5, 3, 1.0)}) {
        ChannelTransforms transforms(g);
        const int n = (int) g.numFaces();
        const Eigen::MatrixXd minusL = -faceMatrix(g, [&](FaceField& f) {
            FaceField out(g);
            StaggeredOperators::applyFaceLaplacian(g, f, 1.0, out);
            f = out;
        });
        for (ThermalForcingType type : {ThermalForcingType::Spectral, ThermalForcingType::StochasticStress}) {
            auto forcing = ThermalForcing::create(type, transforms);
            const int numNormals = (int) forcing->numNormals();
            // The spectral generator is square (one normal per face); the stresses are about three per face.
            EXPECT_EQ(numNormals, type == ThermalForcingType::Spectral ? n : (int) (2 * g.numFaces() + g.numColumns() * (3 * g.nz + 2)));
            const double scale = 1.7;
            const Eigen::MatrixXd H = matrixOf(numNormals, n, [&](const double* xi, double* out) {
                FaceField f(g);
                forcing->generate(xi, scale, f);
                pack(f, out);
            });
            EXPECT_LT(relativeError(H * H.transpose(), scale * scale * minusL), 1e-13)
                << thermalForcings().name(type) << " " << g.nx << "x" << g.ny << "x" << g.nz;
        }
    }
}

TEST(ThermalForcing, SampledCovarianceOn20CubedMatchesFig2) {
    // The paper's Fig. 2 check: the covariance of g at a face near the centre with its neighbours is
    // -Lf (times the scale): 6/h^2 on the diagonal, -1/h^2 for each nearest neighbour, 0 beyond. The
    // field is statistically invariant under x, y translations, so every (i, j) contributes a sample.
    const ChannelGrid g(20, 20, 20, 1.0);
    ChannelTransforms transforms(g);
    SpectralThermalForcing forcing(transforms);
    RandomStream random(2024);
    std::vector<double> xi(forcing.numNormals());
    FaceField f(g);
    const int k0 = 10, numBatches = 20, realisationsPerBatch = 10;
    const int offsets[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 0, 1}, {2, 0, 0}};
    const double expected[4] = {6.0, -1.0, -1.0, 0.0};
    for (int c = 0; c < 3; c++) {
        std::vector<double> batchMeans[4];
        for (int b = 0; b < numBatches; b++) {
            double sums[4] = {0, 0, 0, 0};
            long count = 0;
            for (int r = 0; r < realisationsPerBatch; r++) {
                random.fillNormals(b * realisationsPerBatch + r, c, xi.size(), xi.data());
                forcing.generate(xi.data(), 1.0, f);
                for (int i = 0; i < g.nx; i++)
                    for (int j = 0; j < g.ny; j++) {
                        const double g0 = f[c][g.index(c, i, j, k0)];
                        for (int o = 0; o < 4; o++)
                            sums[o] += g0 * f[c][g.index(c, (i + offsets[o][0]) % g.nx, j, k0 + offsets[o][2])];
                        count++;
                    }
            }
            for (int o = 0; o < 4; o++)
                batchMeans[o].push_back(sums[o] / count);
        }
        for (int o = 0; o < 4; o++) {
            double mean = 0, var = 0;
            for (double m : batchMeans[o])
                mean += m / numBatches;
            for (double m : batchMeans[o])
                var += (m - mean) * (m - mean) / (numBatches - 1);
            const double standardError = std::sqrt(var / numBatches);
            // About 0.02 (of 6) for the diagonal; the tolerance is 4 standard errors.
            EXPECT_NEAR(mean, expected[o], 4.0 * standardError) << "component " << c << " offset " << o << " SE " << standardError;
            EXPECT_LT(standardError, 0.05);
        }
    }
}
