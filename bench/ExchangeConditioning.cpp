// The conditioning of the implicit exchange solve (I + c W) dp = b as the ImpulseSolver sees it, i.e. after its
// Jacobi scaling, for random trimers in the paper's 60 x 30 x 20 channel (Sec. 5.5's beads and drag, dt 0.1 ps):
// extreme eigenvalues by Lanczos (80 steps, full reorthogonalisation), the condition number kappa, and the
// conjugate-gradient bound (sqrt kappa - 1)/(sqrt kappa + 1) on the residual's fall per iteration.
//   build/bench/ExchangeConditioning [numTrimers ...]      (default: 100 and 1050, the dilute and dense scenes)
#include "selm/ChannelTransforms.h"
#include "selm/SlipResponse.h"
#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

using namespace SELM;
using OpenMM::Vec3;

namespace {

using Vectors = std::vector<Vec3>;

double dotv(const Vectors& a, const Vectors& b) {
    double s = 0.0;
    for (std::size_t i = 0; i < a.size(); i++)
        s += a[i].dot(b[i]);
    return s;
}

// Three beads 1 nm apart on a line of random direction, centres uniform in the channel's middle 16 nm.
Vectors randomTrimers(int numTrimers, std::mt19937& rng) {
    std::uniform_real_distribution<double> uniform(0, 1);
    std::normal_distribution<double> normal;
    Vectors x;
    for (int t = 0; t < numTrimers; t++) {
        const Vec3 centre(60 * uniform(rng), 30 * uniform(rng), 2 + 16 * uniform(rng));
        Vec3 d(normal(rng), normal(rng), normal(rng));
        d *= 1.0 / std::sqrt(d.dot(d));
        for (int b = -1; b <= 1; b++)
            x.push_back(centre + d * b);
    }
    return x;
}

void report(int numTrimers) {
    const ChannelGrid grid(60, 30, 20, 1.0);
    const double density = 602.2, mass = 19200.0, drag = 6 * M_PI * 602.2 * 5.0, dt = 0.1, c = 0.5 * drag * dt;  // midpoint: c = x/2
    ChannelTransforms transforms(grid);
    PressureProjection projection(transforms);
    KernelCoupling coupling(grid, PeskinKernel());
    std::mt19937 rng(2);
    coupling.locate(randomTrimers(numTrimers, rng));
    const std::size_t n = coupling.numParticles();
    SlipResponse response(coupling, projection, density);
    const std::vector<double> inverseMass(n, 1.0 / mass);
    Vectors scale(n);  // D^-1/2, D the ImpulseSolver's Jacobi diagonal
    for (std::size_t p = 0; p < n; p++)
        for (int k = 0; k < 3; k++)
            scale[p][k] = 1.0 / std::sqrt(1.0 + c * (1.0 / mass + (2.0 / 3.0) * coupling.sumSquaredWeights((int) p, k) / density));
    FaceField share(grid);
    Vectors scaled(n), product;
    auto apply = [&](const Vectors& q, Vectors& out) {  // D^-1/2 (I + c W) D^-1/2 q
        for (std::size_t p = 0; p < n; p++)
            for (int k = 0; k < 3; k++)
                scaled[p][k] = q[p][k] * scale[p][k];
        response.apply(inverseMass, scaled, product, share);
        out.resize(n);
        for (std::size_t p = 0; p < n; p++)
            for (int k = 0; k < 3; k++)
                out[p][k] = (scaled[p][k] + c * product[p][k]) * scale[p][k];
    };
    const int steps = 80;
    std::normal_distribution<double> normal;
    std::vector<Vectors> basis;
    Vectors q(n), w;
    for (Vec3& v : q)
        v = Vec3(normal(rng), normal(rng), normal(rng));
    const double norm = std::sqrt(dotv(q, q));
    for (Vec3& v : q)
        v *= 1.0 / norm;
    Eigen::MatrixXd T = Eigen::MatrixXd::Zero(steps, steps);
    for (int k = 0; k < steps; k++) {
        basis.push_back(q);
        apply(q, w);
        for (int pass = 0; pass < 2; pass++)
            for (int j = 0; j <= k; j++) {
                const double overlap = dotv(w, basis[j]);
                if (pass == 0 && j >= k - 1)
                    T(j, k) = T(k, j) = overlap;
                for (std::size_t i = 0; i < n; i++)
                    w[i] -= basis[j][i] * overlap;
            }
        const double beta = std::sqrt(dotv(w, w));
        if (k + 1 < steps)
            T(k + 1, k) = T(k, k + 1) = beta;
        for (std::size_t i = 0; i < n; i++)
            q[i] = w[i] * (1.0 / beta);
    }
    const Eigen::VectorXd ritz = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(T).eigenvalues();
    const double kappa = ritz[steps - 1] / ritz[0], rate = (std::sqrt(kappa) - 1) / (std::sqrt(kappa) + 1);
    std::printf("| %d | %zu | %.4f | %.4f %.4f %.4f %.4f | %.3f | %.3f | %.0f |\n", numTrimers, n, ritz[0], ritz[steps - 4], ritz[steps - 3],
                ritz[steps - 2], ritz[steps - 1], kappa, rate, std::ceil(std::log(1e-8) / std::log(rate)));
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
