// Would a better preconditioner cut the implicit exchange's conjugate-gradient iterations? For random trimers in
// the paper's 60 x 30 x 20 channel (the dense scene's 1050 by default; Sec. 5.5's beads and drag, dt 0.1 ps) this
// forms the whole matrix A = I + c W column by column (3N products with W: a minute and 8 (3N)^2 bytes, 0.7 GB
// dense) and compares block preconditioners B on it, each with the best blocks it could have:
//   - none, the ImpulseSolver's Jacobi diagonal, the exact diagonal, the exact 3 x 3 block of each bead;
//   - the exact 9 x 9 block of each trimer (what a bonded-cluster preconditioner could at most capture);
//   - each trimer's block of the local matrix (1 + c/m) I + (2/3) c Gamma Lambda / rho (no projection: sparse and
//     cheap to form, the "local W" of TIME-STEPPING.md).
// For each: CG iterations to a relative residual 1e-8 for a random right-hand side, and the extreme eigenvalues
// of B^-1/2 A B^-1/2 (Lanczos). It then locates the top of the spectrum: the participation number of the top
// eigenvector (how many beads it moves) and the Rayleigh quotient of a uniform translation (an extended mode).
//   build/bench/ExchangePreconditioners [numTrimers]
#include "DenseConjugateGradient.h"
#include "ExchangeScene.h"
#include "selm/Lanczos.h"
#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>

using namespace SELM;
using OpenMM::Vec3;
using Matrix = Eigen::MatrixXd;
using Vector = Eigen::VectorXd;

namespace {

// z = B^-1 r for a block-diagonal B of equal blocks, each kept as its Cholesky factor (B = L L^T).
struct BlockPreconditioner {
    int blockSize;
    std::vector<Eigen::LLT<Matrix>> blocks;

    // block(s): the size x size block that starts at row and column s.
    BlockPreconditioner(int n, int size, const std::function<Matrix(int)>& block) : blockSize(size) {
        for (int s = 0; s < n; s += size)
            blocks.emplace_back(block(s));
    }
    Vector solve(const Vector& r) const {
        Vector z(r.size());
        for (std::size_t k = 0; k < blocks.size(); k++)
            z.segment(k * blockSize, blockSize) = blocks[k].solve(r.segment(k * blockSize, blockSize));
        return z;
    }
    // y = L^-1 x and y = L^-T x, blockwise: B^-1/2 A B^-1/2 in its symmetric form L^-1 A L^-T.
    Vector lowerSolve(const Vector& x) const {
        Vector y(x.size());
        for (std::size_t k = 0; k < blocks.size(); k++)
            y.segment(k * blockSize, blockSize) = blocks[k].matrixL().solve(x.segment(k * blockSize, blockSize));
        return y;
    }
    Vector upperSolve(const Vector& x) const {
        Vector y(x.size());
        for (std::size_t k = 0; k < blocks.size(); k++)
            y.segment(k * blockSize, blockSize) = blocks[k].matrixU().solve(x.segment(k * blockSize, blockSize));
        return y;
    }
};

} // namespace

int main(int argc, char** argv) {
    const int numTrimers = (argc > 1 ? std::atoi(argv[1]) : 1050);
    ExchangeScene scene(numTrimers);
    const double c = ExchangeScene::c, mass = ExchangeScene::mass, density = ExchangeScene::density;
    const int numBeads = scene.numBeads(), n = 3 * numBeads;
    const Matrix A = scene.matrix();
    // The local matrix's trimer blocks: localBlocks(i, j - first) for i, j in the trimer whose first row is first.
    Matrix localBlocks = Matrix::Zero(n, 9);
    FaceField spread(scene.grid);
    std::vector<Vec3> unit(numBeads), interpolated;
    for (int j = 0; j < n; j++) {
        unit.assign(numBeads, Vec3());
        unit[j / 3][j % 3] = 1.0;
        spread.setZero();
        scene.coupling.spread(unit, spread);
        scene.coupling.interpolate(spread, interpolated);
        const Vector column = flatten(interpolated) * ((2.0 / 3.0) * c / density);
        const int first = (j / 9) * 9;
        localBlocks.block(first, j - first, 9, 1) = column.segment(first, 9);
        localBlocks(j, j - first) += 1.0 + c / mass;
    }

    std::mt19937 rng(7);
    std::normal_distribution<double> normal;
    Vector b(n);
    for (int i = 0; i < n; i++)
        b[i] = normal(rng);
    std::printf("%d trimers, %d beads, c = %.1f, c/m = %.3f, c/(rho h^3) = %.3f\n\n", numTrimers, numBeads, c, c / mass, c / density);
    std::printf("| preconditioner | CG iterations to 1e-8 | lowest eigenvalue | highest | kappa |\n|---|---|---|---|---|\n");
    auto report = [&](const char* name, int blockSize, const std::function<Matrix(int)>& block) {
        const BlockPreconditioner B(n, blockSize, block);
        const ParticleOperator scaled = [&](const std::vector<Vec3>& q, std::vector<Vec3>& out) {
            out = unflatten(B.lowerSolve(A * B.upperSolve(flatten(q))));
        };
        const Eigen::VectorXd ritz = lanczosRitzValues(scaled, unflatten(b), 80);
        const double lowest = ritz[0], highest = ritz[ritz.size() - 1];
        std::printf("| %s | %d | %.4f | %.4f | %.3f |\n", name, conjugateGradientIterations(A, b, [&](const Vector& r) { return B.solve(r); }, 1e-8), lowest, highest, highest / lowest);
    };
    auto scalar = [](double x) { return Matrix::Constant(1, 1, x); };
    report("none", 1, [&](int) { return scalar(1.0); });
    report("Jacobi (the ImpulseSolver's)", 1, [&](int i) { return scalar(scene.jacobi(i / 3, i % 3)); });
    report("exact diagonal", 1, [&](int i) { return scalar(A(i, i)); });
    report("exact 3 x 3 bead blocks", 3, [&](int s) { return Matrix(A.block(s, s, 3, 3)); });
    report("exact 9 x 9 trimer blocks", 9, [&](int s) { return Matrix(A.block(s, s, 9, 9)); });
    report("local (unprojected) 9 x 9 trimer blocks", 9, [&](int s) { return Matrix(localBlocks.block(s, 0, 9, 9)); });

    // The top of the spectrum: power iteration on A - (1 + c/m) I (its lowest eigenvalue is 0, so it converges
    // to the top), then how many beads the eigenvector moves.
    Vector top = b.normalized();
    for (int iteration = 0; iteration < 300; iteration++)
        top = (A * top - (1.0 + c / mass) * top).normalized();
    double sum2 = 0.0, sum4 = 0.0;
    for (int p = 0; p < numBeads; p++) {
        const double w = top.segment(3 * p, 3).squaredNorm();
        sum2 += w;
        sum4 += w * w;
    }
    std::printf("\ntop eigenvalue of A %.4f (floor 1 + c/m = %.4f); its eigenvector moves %.1f beads (participation number)\n",
                top.dot(A * top), 1.0 + c / mass, sum2 * sum2 / sum4);
    for (int k = 0; k < 3; k++) {
        Vector uniform = Vector::Zero(n);
        for (int p = 0; p < numBeads; p++)
            uniform[3 * p + k] = 1.0;
        uniform.normalize();
        std::printf("uniform translation along %c: Rayleigh quotient %.4f\n", "xyz"[k], uniform.dot(A * uniform));
    }
}
