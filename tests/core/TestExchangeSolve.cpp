// The implicit exchanges' conjugate-gradient solve (I + c W) dp = b stops at the relative residual `tol`. Since W is
// positive definite, every eigenvalue of I + c W is at least 1, so the impulse's error is at most the residual:
// |dp - dp*| <= tol |b|, whatever the conditioning (heavy beads take more iterations, not a larger error). The
// error is then a fraction tol of the step's own drag-and-noise impulse; this test holds the solver to that bound.
#include "RandomFields.h"
#include "selm/DragExchange.h"
#include <cmath>
#include <cstdio>
#include <gtest/gtest.h>
#include <random>

using namespace SELM;
using OpenMM::Vec3;

namespace {
double norm(const std::vector<Vec3>& a) {
    double s = 0.0;
    for (const Vec3& x : a)
        s += x.dot(x);
    return std::sqrt(s);
}

double distance(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
    double s = 0.0;
    for (std::size_t i = 0; i < a.size(); i++)
        s += (a[i] - b[i]).dot(a[i] - b[i]);
    return std::sqrt(s);
}
} // namespace

TEST(ExchangeSolve, ImpulseErrorIsAtMostToleranceTimesTheRightHandSide) {
    ChannelParameters p;
    p.grid = ChannelGrid(16, 12, 10, 1.0);
    p.timeStep = 0.1;
    p.drag = 5.676e4;  // 6 pi mu (5 nm) in water, the trimer scenes'
    const ChannelTransforms transforms(p.grid);
    PressureProjection projection(transforms, Parallel::serial());
    KernelCoupling coupling(p.grid, PeskinKernel());
    // 400 beads in 1920 cells: kernels overlap about as much as in the dense scene; some beads sit near the walls.
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> uniform(0, 1);
    std::vector<Vec3> beads(400);
    for (Vec3& r : beads)
        r = Vec3(16 * uniform(rng), 12 * uniform(rng), 0.3 + 9.4 * uniform(rng));
    coupling.locate(beads);
    const std::vector<Vec3> b = SELM::Test::randomVectors(beads.size(), rng);
    const double c = 0.5 * p.drag * p.timeStep;  // the midpoint exchange's
    // The trimer beads' excess mass, and 100 rho h^3 (the ill-conditioned case of TIME-STEPPING.md).
    for (double mass : {19200.0, 100 * 602.2}) {
        const std::vector<double> inverseMass(beads.size(), 1.0 / mass);
        std::vector<Vec3> exact, dp;
        FaceField share(p.grid);
        p.exchangeTolerance = 1e-14;
        const int exactIterations = ImpulseSolver(p, coupling, projection).solve(inverseMass, c, b, exact, share);
        int previous = exactIterations;
        for (double tol : {1e-8, 1e-6, 1e-4}) {
            p.exchangeTolerance = tol;
            const int iterations = ImpulseSolver(p, coupling, projection).solve(inverseMass, c, b, dp, share);
            EXPECT_LT(iterations, previous) << "mass " << mass << ", tolerance " << tol;
            previous = iterations;
            const double error = distance(dp, exact) / norm(b);
            EXPECT_LE(error, tol + 1e-14) << "mass " << mass << ", tolerance " << tol << ", " << iterations << " iterations";
            std::printf("mass %7.0f Da, tolerance %.0e: %2d iterations (%d to 1e-14), |dp - dp*| / |b| = %.2e\n", mass, tol, iterations,
                        exactIterations, error);
        }
    }
}
