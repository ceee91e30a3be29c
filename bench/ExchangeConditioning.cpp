// The conditioning of the implicit exchange solve (I + c W) dp = b as the ImpulseSolver sees it, i.e. after its
// Jacobi scaling, for random trimers in the paper's 60 x 30 x 20 channel (Sec. 5.5's beads and drag, dt 0.1 ps):
// extreme eigenvalues by Lanczos (80 steps, full reorthogonalisation), the condition number kappa, and the
// conjugate-gradient bound (sqrt kappa - 1)/(sqrt kappa + 1) on the residual's fall per iteration.
//   build/bench/ExchangeConditioning [numTrimers ...]      (default: 100 and 1050, the dilute and dense scenes)
#include "ExchangeScene.h"
#include "selm/Lanczos.h"
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

using namespace SELM;
using OpenMM::Vec3;

namespace {

using Vectors = std::vector<Vec3>;

void report(int numTrimers) {
    ExchangeScene scene(numTrimers);
    const double c = ExchangeScene::c;
    const std::size_t n = scene.coupling.numParticles();
    Vectors scale(n);  // D^-1/2, D the ImpulseSolver's Jacobi diagonal
    for (std::size_t p = 0; p < n; p++)
        for (int k = 0; k < 3; k++)
            scale[p][k] = 1.0 / std::sqrt(scene.jacobi((int) p, k));
    FaceField share(scene.grid);
    Vectors scaled(n), product;
    auto apply = [&](const Vectors& q, Vectors& out) {  // D^-1/2 (I + c W) D^-1/2 q
        for (std::size_t p = 0; p < n; p++)
            for (int k = 0; k < 3; k++)
                scaled[p][k] = q[p][k] * scale[p][k];
        scene.response.apply(scene.inverseMass, scaled, product, share);
        out.resize(n);
        for (std::size_t p = 0; p < n; p++)
            for (int k = 0; k < 3; k++)
                out[p][k] = (scaled[p][k] + c * product[p][k]) * scale[p][k];
    };
    std::mt19937 rng(3);
    std::normal_distribution<double> normal;
    Vectors start(n);
    for (Vec3& v : start)
        v = Vec3(normal(rng), normal(rng), normal(rng));
    const int steps = 80;
    const Eigen::VectorXd ritz = lanczosRitzValues(apply, start, steps);
    const int last = (int) ritz.size() - 1;
    const double kappa = ritz[last] / ritz[0], rate = (std::sqrt(kappa) - 1) / (std::sqrt(kappa) + 1);
    std::printf("| %d | %zu | %.4f | %.4f %.4f %.4f %.4f | %.3f | %.3f | %.0f |\n", numTrimers, n, ritz[0], ritz[last - 3], ritz[last - 2],
                ritz[last - 1], ritz[last], kappa, rate, std::ceil(std::log(1e-8) / std::log(rate)));
}

} // namespace

int main(int argc, char** argv) {
    std::printf("| trimers | beads | lowest eigenvalue | four highest | kappa | CG bound per iteration | iterations to 1e-8 (bound) |\n");
    std::printf("|---|---|---|---|---|---|---|\n");
    if (argc < 2) {
        report(100);
        report(1050);
    }
    for (int i = 1; i < argc; i++)
        report(std::atoi(argv[i]));
}
