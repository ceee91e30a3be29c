// The per-mode exact Stokes solve against a direct sparse solve of the whole saddle-point system.
#include "LinearMaps.h"
#include "selm/ModeStokesSolver.h"
#include "selm/StaggeredOperators.h"
#include <Eigen/Sparse>
#include <Eigen/SparseLU>
#include <gtest/gtest.h>
#include <random>

using namespace SELM;
using namespace SELM::Test;

namespace {

// (alpha - beta Lf) u + G p = r, D u = 0, with the pressure pinned at cell 0 in place of the one redundant
// divergence row (the rows of D sum to zero).
Eigen::VectorXd directSolve(const ChannelGrid& g, double alpha, double beta, const Eigen::VectorXd& r) {
    const int nf = (int) g.numFaces(), nc = (int) g.numCells();
    const Eigen::MatrixXd L = faceMatrix(g, [&](FaceField& f) {
        FaceField out(g);
        StaggeredOperators::applyFaceLaplacian(g, f, 1.0, out);
        f = out;
    });
    const Eigen::MatrixXd D = matrixOf(nf, nc, [&](const double* in, double* out) {
        FaceField u(g);
        unpack(in, u);
        CellField d;
        StaggeredOperators::divergence(g, u, d);
        std::copy(d.begin(), d.end(), out);
    });
    std::vector<Eigen::Triplet<double>> entries;
    for (int i = 0; i < nf; i++)
        for (int j = 0; j < nf; j++) {
            const double a = (i == j ? alpha : 0.0) - beta * L(i, j);
            if (a != 0.0)
                entries.emplace_back(i, j, a);
        }
    for (int c = 0; c < nc; c++)
        for (int f = 0; f < nf; f++)
            if (D(c, f) != 0.0) {
                entries.emplace_back(f, nf + c, -D(c, f));  // G = -D^T
                if (c != 0)
                    entries.emplace_back(nf + c, f, D(c, f));
            }
    entries.emplace_back(nf, nf, 1.0);
    Eigen::SparseMatrix<double> A(nf + nc, nf + nc);
    A.setFromTriplets(entries.begin(), entries.end());
    Eigen::SparseLU<Eigen::SparseMatrix<double>> lu(A);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(nf + nc);
    rhs.head(nf) = r;
    return lu.solve(rhs).head(nf);
}

Eigen::VectorXd modeSolve(const ChannelGrid& g, double alpha, double beta, const Eigen::VectorXd& r) {
    ChannelTransforms transforms(g);
    ModeStokesSolver solver(g);
    solver.configure(alpha, beta);
    FaceField f(g);
    unpack(r.data(), f);
    SpectralArray s[3];
    for (int c = 0; c < 3; c++) {
        s[c] = transforms.makeSpectrum(g.columnLength(c));
        transforms.forwardXY(g.columnLength(c), f[c].data(), s[c].data());
    }
    solver.solve(s[0], s[1], s[2]);
    for (int c = 0; c < 3; c++) {
        transforms.inverseXY(g.columnLength(c), s[c].data(), f[c].data());
        for (double& x : f[c])
            x /= (double) g.nx * g.ny;
    }
    Eigen::VectorXd u(g.numFaces());
    pack(f, u.data());
    return u;
}

} // namespace

TEST(ModeStokesSolver, MatchesDirectSparseSolve) {
    std::mt19937 rng(7);
    std::normal_distribution<double> normal;
    struct Case {
        ChannelGrid grid;
        double alpha, beta;
    };
    // Crank-Nicolson (rho/dt, mu/2) at small and huge nu dt/h^2, and steady Stokes (alpha = 0).
    for (const Case& c : {Case{ChannelGrid(4, 5, 3, 1.0), 602.2 / 0.1, 301.1}, Case{ChannelGrid(5, 4, 4, 0.7), 1.0, 1e3},
                          Case{ChannelGrid(4, 4, 2, 1.0), 0.0, 602.2}, Case{ChannelGrid(6, 5, 5, 1.2), 0.0, 1.0}}) {
        Eigen::VectorXd r(c.grid.numFaces());
        for (int i = 0; i < r.size(); i++)
            r[i] = normal(rng);
        const Eigen::VectorXd expected = directSolve(c.grid, c.alpha, c.beta, r);
        const Eigen::VectorXd actual = modeSolve(c.grid, c.alpha, c.beta, r);
        EXPECT_LT((actual - expected).norm() / expected.norm(), 1e-12) << c.grid.nx << "x" << c.grid.ny << "x" << c.grid.nz << " alpha " << c.alpha;
        FaceField u(c.grid);
        unpack(actual.data(), u);
        CellField div;
        StaggeredOperators::divergence(c.grid, u, div);
        double maxDiv = 0;
        for (double d : div)
            maxDiv = std::max(maxDiv, std::abs(d));
        EXPECT_LT(maxDiv, 1e-12 * actual.lpNorm<Eigen::Infinity>());
    }
}
