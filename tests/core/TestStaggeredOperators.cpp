// Exact identities of the discrete operators (Eqs. 12-15) with their no-slip wall rows.
#include "LinearMaps.h"
#include "selm/LaplacianSymbols.h"
#include "selm/StaggeredOperators.h"
#include <gtest/gtest.h>

using namespace SELM;
using namespace SELM::Test;

namespace {
const ChannelGrid grids[] = {ChannelGrid(4, 5, 3, 0.7), ChannelGrid(5, 4, 2, 1.0), ChannelGrid(4, 4, 4, 1.3)};

Eigen::MatrixXd divergenceMatrix(const ChannelGrid& g) {
    return matrixOf((int) g.numFaces(), (int) g.numCells(), [&](const double* in, double* out) {
        FaceField u(g);
        unpack(in, u);
        CellField d;
        StaggeredOperators::divergence(g, u, d);
        std::copy(d.begin(), d.end(), out);
    });
}

Eigen::MatrixXd gradientMatrix(const ChannelGrid& g) {
    return matrixOf((int) g.numCells(), (int) g.numFaces(), [&](const double* in, double* out) {
        CellField p(in, in + g.numCells());
        FaceField grad;
        StaggeredOperators::gradient(g, p, grad);
        pack(grad, out);
    });
}

Eigen::MatrixXd laplacianMatrix(const ChannelGrid& g) {
    return faceMatrix(g, [&](FaceField& f) {
        FaceField out(g);
        StaggeredOperators::applyFaceLaplacian(g, f, 1.0, out);
        f = out;
    });
}
} // namespace

TEST(StaggeredOperators, GradientIsMinusDivergenceTranspose) {
    for (const ChannelGrid& g : grids) {
        const Eigen::MatrixXd D = divergenceMatrix(g), G = gradientMatrix(g);
        EXPECT_LT(relativeError(G, -D.transpose()), 1e-15);
    }
}

TEST(StaggeredOperators, FaceLaplacianIsSymmetricNegativeDefinite) {
    for (const ChannelGrid& g : grids) {
        const Eigen::MatrixXd L = laplacianMatrix(g);
        EXPECT_LT(relativeError(L, L.transpose()), 1e-15);
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(L);
        // No-slip walls leave no null mode; the extreme eigenvalues are those of the sine/Fourier symbols.
        double smallest = 1e300, largest = 0;
        for (int kx = 0; kx < g.nx; kx++)
            for (int ky = 0; ky < g.ny; ky++)
                for (int n = 1; n <= g.nz; n++) {
                    const double s = LaplacianSymbols::horizontal(g, kx, ky) + LaplacianSymbols::vertical(g, n);
                    smallest = std::min(smallest, s);
                    largest = std::max(largest, s);
                }
        EXPECT_NEAR(-eig.eigenvalues().maxCoeff(), smallest, 1e-12 * largest);
        EXPECT_NEAR(-eig.eigenvalues().minCoeff(), largest, 1e-12 * largest);
    }
}

TEST(StaggeredOperators, WallRowsAreOddReflectionForUVAndZeroWallFacesForW) {
    const ChannelGrid g(4, 4, 3, 1.0);
    const Eigen::MatrixXd L = laplacianMatrix(g);
    // u at (0,0,k=0): neighbours in x, y (4), above (1), the ghost below is -u: diagonal -(6 + 1).
    const int u0 = (int) g.index(0, 0, 0, 0);
    EXPECT_DOUBLE_EQ(L(u0, u0), -7.0);
    EXPECT_DOUBLE_EQ(L(u0, (int) g.index(0, 0, 0, 1)), 1.0);
    const int uMid = (int) g.index(0, 1, 2, 1);
    EXPECT_DOUBLE_EQ(L(uMid, uMid), -6.0);
    // w at the first interior face: the wall face below holds w = 0.
    const int wOffset = (int) (g.numComponent(0) + g.numComponent(1));
    const int w0 = wOffset + (int) g.index(2, 1, 1, 0);
    EXPECT_DOUBLE_EQ(L(w0, w0), -6.0);
}

TEST(StaggeredOperators, CellLaplacianIsDivergenceOfGradientWithNeumannWalls) {
    const ChannelGrid g(4, 5, 3, 1.0);
    const Eigen::MatrixXd Lc = divergenceMatrix(g) * gradientMatrix(g);
    // Constants are its null space (Neumann), and a cell next to a wall has 5 neighbours.
    EXPECT_LT((Lc * Eigen::VectorXd::Ones(g.numCells())).norm(), 1e-13);
    const int c0 = (int) g.cell(1, 1, 0);
    EXPECT_DOUBLE_EQ(Lc(c0, c0), -5.0);
    EXPECT_DOUBLE_EQ(Lc((int) g.cell(1, 1, 1), (int) g.cell(1, 1, 1)), -6.0);
}
