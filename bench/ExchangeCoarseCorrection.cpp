// Would a global, coarse-grid correction cut the implicit exchange's conjugate-gradient iterations, where local
// blocks do not (ExchangePreconditioners)? For random trimers in the paper's 60 x 30 x 20 channel (the dense
// scene's 1050 by default) this forms the whole matrix A = I + c W (a minute, 0.7 GB) and adds to the
// ImpulseSolver's Jacobi diagonal D the best coarse correction a coarse space R could give: the exact Galerkin
// matrix A_c = R A R^T, so Q = R^T A_c^-1 R. Two ways to combine them:
//   - additive:  B^-1 = D^-1 + Q (undamped);
//   - balancing: B^-1 = Q + (I - Q A) D^-1 (I - A Q)  (the coarse space solved exactly, D on the rest; each
//     application costs two more products with A, which the counts leave out).
// Coarse spaces, one per bead component: trilinear hat functions on a coarse grid of spacing about H (periodic in
// x and y, nodes on both walls), and aggregates (a bead's coarse cell of size about H, piecewise constant).
// Forming A_c exactly costs one product with W per coarse unknown, so these are bounds on what an affordable
// coarse operator could gain, not a method. With --spectrum it also gives the bound for any coarse space of m
// unknowns: CG on D^-1/2 A D^-1/2 with its top m eigenvectors deflated exactly (all eigenvalues; 3 more minutes).
// (With Jacobi alone CG needs 9 / 12 iterations to 1e-6 / 1e-8; to 1e-6 the balancing correction saves at most 2
// with 108-3063 coarse unknowns, 3 with 5244, more than half of 3N; the exact top 3000 eigenvectors save 4.)
//   build/bench/ExchangeCoarseCorrection [numTrimers] [--spectrum]
#include "DenseConjugateGradient.h"
#include "ExchangeScene.h"
#include <Eigen/Sparse>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <random>
#include <string>

using namespace SELM;
using OpenMM::Vec3;
using Matrix = Eigen::MatrixXd;
using Vector = Eigen::VectorXd;
using Sparse = Eigen::SparseMatrix<double, Eigen::RowMajor>;

namespace {

// Nodes along one axis of length L at spacing L / count; periodic axes wrap, the wall axis has count + 1 nodes.
struct CoarseAxis {
    double length;
    int count;
    bool periodic;
    int nodes() const { return periodic ? count : count + 1; }
    double spacing() const { return length / count; }
    // The (node, weight) pairs of the hat functions at coordinate x.
    std::vector<std::pair<int, double>> hats(double x) const {
        const double s = x / spacing();
        const int left = (int) std::floor(s);
        const double f = s - left;
        auto node = [&](int i) { return periodic ? ((i % count) + count) % count : std::min(std::max(i, 0), count); };
        return {{node(left), 1.0 - f}, {node(left + 1), f}};
    }
    // The aggregate (coarse cell) of coordinate x.
    int cell(double x) const {
        const int i = (int) std::floor(x / spacing());
        return periodic ? ((i % count) + count) % count : std::min(std::max(i, 0), count - 1);
    }
};

// R: one row per (coarse function, component) that touches a bead; column 3p + k for bead p, component k.
Sparse restriction(const std::vector<Vec3>& positions, const CoarseAxis (&axes)[3], bool hats) {
    std::map<long, int> rowOf;
    std::vector<Eigen::Triplet<double>> entries;
    const int n = 3 * (int) positions.size();
    for (std::size_t p = 0; p < positions.size(); p++) {
        std::vector<std::pair<long, double>> functions;
        if (hats) {
            for (const auto& [i, wx] : axes[0].hats(positions[p][0]))
                for (const auto& [j, wy] : axes[1].hats(positions[p][1]))
                    for (const auto& [k, wz] : axes[2].hats(positions[p][2]))
                        if (wx * wy * wz > 0)
                            functions.push_back({((long) i * axes[1].nodes() + j) * axes[2].nodes() + k, wx * wy * wz});
        } else {
            functions.push_back({((long) axes[0].cell(positions[p][0]) * axes[1].nodes() + axes[1].cell(positions[p][1])) * axes[2].nodes()
                                     + axes[2].cell(positions[p][2]), 1.0});
        }
        for (const auto& [function, weight] : functions)
            for (int k = 0; k < 3; k++) {
                const auto row = rowOf.emplace(3 * function + k, (int) rowOf.size()).first->second;
                entries.emplace_back(row, 3 * (int) p + k, weight);
            }
    }
    Sparse R((int) rowOf.size(), n);
    R.setFromTriplets(entries.begin(), entries.end());
    return R;
}

} // namespace

int main(int argc, char** argv) {
    const int numTrimers = (argc > 1 && argv[1][0] != '-' ? std::atoi(argv[1]) : 1050);
    const bool spectrum = (std::string(argv[argc - 1]) == "--spectrum");
    ExchangeScene scene(numTrimers);
    const int n = 3 * scene.numBeads();
    const Matrix A = scene.matrix();
    Vector jacobi(n);
    for (int i = 0; i < n; i++)
        jacobi[i] = scene.jacobi(i / 3, i % 3);
    std::mt19937 rng(7);
    std::normal_distribution<double> normal;
    Vector b(n);
    for (int i = 0; i < n; i++)
        b[i] = normal(rng);
    auto iterations = [&](const Preconditioner& B) {
        return std::to_string(conjugateGradientIterations(A, b, B, 1e-6)) + " / " + std::to_string(conjugateGradientIterations(A, b, B, 1e-8));
    };

    std::printf("%d trimers, %d beads; CG iterations to 1e-6 / 1e-8 for one random right-hand side\n\n", numTrimers, n / 3);
    std::printf("| coarse space | spacing H (nm) | coarse unknowns | additive | balancing |\n|---|---|---|---|---|\n");
    std::printf("| none (Jacobi alone) | | 0 | %s | |\n", iterations([&](const Vector& r) { return Vector(r.cwiseQuotient(jacobi)); }).c_str());
    for (bool hats : {true, false})
        for (double H : {10.0, 6.0, 5.0, 3.0, 2.0}) {
            const CoarseAxis axes[3] = {{60, (int) std::lround(60 / H), true}, {30, (int) std::lround(30 / H), true}, {20, (int) std::lround(20 / H), false}};
            const Sparse R = restriction(scene.positions, axes, hats);
            if (R.rows() >= n)
                continue;
            const Matrix AR = A * R.transpose();
            const Eigen::LLT<Matrix> coarse(R * AR);
            if (coarse.info() != Eigen::Success) {
                std::printf("| %s | %.0f | %ld | A_c not positive definite (rank-deficient R) | |\n", hats ? "trilinear hats" : "aggregates", H, (long) R.rows());
                continue;
            }
            auto Q = [&](const Vector& r) { return Vector(R.transpose() * coarse.solve(R * r)); };
            const std::string additive = iterations([&](const Vector& r) { return Vector(r.cwiseQuotient(jacobi) + Q(r)); });
            const std::string balancing = iterations([&](const Vector& r) {
                const Vector q = Q(r), s = r - A * q, t = s.cwiseQuotient(jacobi);
                return Vector(q + t - Q(A * t));
            });
            std::printf("| %s | %.0f | %ld | %s | %s |\n", hats ? "trilinear hats" : "aggregates", H, (long) R.rows(), additive.c_str(), balancing.c_str());
        }
    if (!spectrum)
        return 0;
    // In the eigenbasis of D^-1/2 A D^-1/2 a random right-hand side is still one of independent normals, and deflating
    // the top m eigenvectors leaves CG on the other eigenvalues.
    const Vector scale = jacobi.cwiseSqrt().cwiseInverse();
    const Vector lambda = Eigen::SelfAdjointEigenSolver<Matrix>(scale.asDiagonal() * A * scale.asDiagonal(), Eigen::EigenvaluesOnly).eigenvalues();
    std::printf("\nJacobi-scaled spectrum %.4f to %.4f; the top m eigenvectors deflated exactly (the best coarse space of m unknowns):\n\n",
                lambda[0], lambda[n - 1]);
    std::printf("| m | CG iterations to 1e-6 / 1e-8 |\n|---|---|\n");
    for (int m : {0, 100, 300, 1000, 3000, 5000}) {
        const Vector kept = lambda.head(n - m), coefficients = b.head(n - m);
        const auto identity = [](const Vector& r) { return r; };
        std::printf("| %d | %d / %d |\n", m, conjugateGradientIterations(kept.asDiagonal(), coefficients, identity, 1e-6),
                    conjugateGradientIterations(kept.asDiagonal(), coefficients, identity, 1e-8));
    }
}
