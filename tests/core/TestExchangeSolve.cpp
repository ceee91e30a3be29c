// The implicit exchanges' conjugate-gradient solve (I + c W) dp = b stops at the relative residual `tol`. Since W is
// positive definite, every eigenvalue of I + c W is at least 1, so the impulse's error is at most the residual:
// |dp - dp*| <= tol |b|, whatever the conditioning (heavy beads take more iterations, not a larger error). The
// error is then a fraction tol of the step's own drag-and-noise impulse; this test holds the solver to that bound.
#include "RandomFields.h"
#include "selm/ConjugateGradients.h"
#include "selm/ImpulseSolver.h"
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <gtest/gtest.h>
#include <random>
#include <string>
#include <vector>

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
        const int exactIterations = ImpulseSolver(p, coupling, projection).solve(inverseMass, {}, c, b, exact, share, 1e-14).iterations;
        int previous = exactIterations;
        for (double tol : {1e-8, 1e-6, 1e-4}) {
            const int iterations = ImpulseSolver(p, coupling, projection).solve(inverseMass, {}, c, b, dp, share, tol).iterations;
            EXPECT_LT(iterations, previous) << "mass " << mass << ", tolerance " << tol;
            previous = iterations;
            const double error = distance(dp, exact) / norm(b);
            EXPECT_LE(error, tol + 1e-14) << "mass " << mass << ", tolerance " << tol << ", " << iterations << " iterations";
            std::printf("mass %7.0f Da, tolerance %.0e: %2d iterations (%d to 1e-14), |dp - dp*| / |b| = %.2e\n", mass, tol, iterations,
                        exactIterations, error);
        }
    }
}

TEST(ExchangeSolve, WithEachParticlesOwnDragTheScaledErrorIsAtMostTheTolerance) {
    // Drags log-uniform over six decades: the solve is (I + c S W S) y = b with s_i = sqrt(drag_i / max drag), every
    // eigenvalue at least 1, so |y - y*| <= tol |b| still holds; dp = S y. The converged dp solves the exchange's own,
    // unsymmetric system (I + c S^2 W) dp = S b (c S^2 = diag(drag_i dt)/2 for the midpoint exchange) to round-off.
    ChannelParameters p;
    p.grid = ChannelGrid(16, 12, 10, 1.0);
    p.timeStep = 0.1;
    const ChannelTransforms transforms(p.grid);
    PressureProjection projection(transforms, Parallel::serial());
    KernelCoupling coupling(p.grid, PeskinKernel());
    std::mt19937 rng(13);
    std::uniform_real_distribution<double> uniform(0, 1);
    std::vector<Vec3> beads(400);
    for (Vec3& r : beads)
        r = Vec3(16 * uniform(rng), 12 * uniform(rng), 0.3 + 9.4 * uniform(rng));
    coupling.locate(beads);
    std::vector<double> drags(beads.size()), scale(beads.size());
    for (double& d : drags)
        d = 5.676e4 * std::pow(10.0, 6.0 * uniform(rng) - 3.0);
    const double largest = *std::max_element(drags.begin(), drags.end());
    for (std::size_t i = 0; i < drags.size(); i++)
        scale[i] = std::sqrt(drags[i] / largest);
    const std::vector<Vec3> b = SELM::Test::randomVectors(beads.size(), rng);
    const double c = 0.5 * largest * p.timeStep;
    const std::vector<double> inverseMass(beads.size(), 1.0 / 19200.0);
    std::vector<Vec3> exact, dp;
    FaceField share(p.grid);
    const int exactIterations = ImpulseSolver(p, coupling, projection).solve(inverseMass, scale, c, b, exact, share, 1e-14).iterations;
    // The unsymmetric system, by the slip response W: (I + c S^2 W) dp - S b.
    SlipResponse response(coupling, projection, p.fluidDensity);
    std::vector<Vec3> Wdp, residual(beads.size()), Sb(beads.size());
    FaceField scratch(p.grid);
    response.apply(inverseMass, exact, Wdp, scratch);
    for (std::size_t i = 0; i < beads.size(); i++) {
        residual[i] = exact[i] + Wdp[i] * (c * scale[i] * scale[i]) - b[i] * scale[i];
        Sb[i] = b[i] * scale[i];
    }
    EXPECT_LT(norm(residual), 1e-12 * norm(Sb));
    auto unscaled = [&](const std::vector<Vec3>& x) {
        std::vector<Vec3> y(x.size());
        for (std::size_t i = 0; i < x.size(); i++)
            y[i] = x[i] / scale[i];
        return y;
    };
    int previous = exactIterations;
    for (double tol : {1e-8, 1e-6, 1e-4}) {
        const int iterations = ImpulseSolver(p, coupling, projection).solve(inverseMass, scale, c, b, dp, share, tol).iterations;
        EXPECT_LT(iterations, previous) << "tolerance " << tol;
        previous = iterations;
        const double error = distance(unscaled(dp), unscaled(exact)) / norm(b);
        EXPECT_LE(error, tol + 1e-14) << "tolerance " << tol << ", " << iterations << " iterations";
        std::printf("drags over six decades, tolerance %.0e: %2d iterations (%d to 1e-14), |S^-1 (dp - dp*)| / |b| = %.2e\n", tol, iterations,
                    exactIterations, error);
    }
    std::printf("drags over six decades: |(I + c S^2 W) dp* - S b| / |S b| = %.2e\n", norm(residual) / norm(Sb));
}

namespace {
// A dense SPD system with the Jacobi preconditioner as a Space of conjugateGradients (ConjugateGradients.h).
struct DenseSpace {
    std::vector<std::vector<double>> A;
    std::vector<double> b, x, r, z, d, q;
    double dotOf(const std::vector<double>& u, const std::vector<double>& v) const {
        double s = 0.0;
        for (std::size_t i = 0; i < u.size(); i++)
            s += u[i] * v[i];
        return s;
    }
    std::array<double, 2> start() {
        const std::size_t n = b.size();
        x.assign(n, 0.0);
        r = b;
        z.resize(n);
        for (std::size_t i = 0; i < n; i++)
            z[i] = r[i] / A[i][i];
        d = z;
        return {dotOf(r, z), dotOf(b, b)};
    }
    double applyOperator() {
        q.assign(b.size(), 0.0);
        for (std::size_t i = 0; i < b.size(); i++)
            for (std::size_t j = 0; j < b.size(); j++)
                q[i] += A[i][j] * d[j];
        return dotOf(d, q);
    }
    std::array<double, 2> advance(double alpha) {
        for (std::size_t i = 0; i < b.size(); i++) {
            x[i] += alpha * d[i];
            r[i] -= alpha * q[i];
            z[i] = r[i] / A[i][i];
        }
        return {dotOf(r, r), dotOf(r, z)};
    }
    void newDirection(double beta) {
        for (std::size_t i = 0; i < b.size(); i++)
            d[i] = z[i] + beta * d[i];
    }
};

DenseSpace randomDenseSpace(std::size_t n, std::mt19937& rng) {
    std::normal_distribution<double> normal;
    std::vector<std::vector<double>> g(n, std::vector<double>(n));
    for (auto& row : g)
        for (double& v : row)
            v = normal(rng);
    DenseSpace s;
    s.A.assign(n, std::vector<double>(n, 0.0));
    for (std::size_t i = 0; i < n; i++)
        for (std::size_t j = 0; j < n; j++) {
            for (std::size_t k = 0; k < n; k++)
                s.A[i][j] += g[i][k] * g[j][k];
            s.A[i][j] += (i == j ? 1.0 : 0.0);
        }
    s.b.resize(n);
    for (double& v : s.b)
        v = normal(rng);
    return s;
}
} // namespace

TEST(ExchangeSolve, ConjugateGradientsStopAtTheToleranceAndReportWhyTheyFail) {
    using Status = ConjugateGradientResult::Status;
    std::mt19937 rng(5);
    DenseSpace s = randomDenseSpace(12, rng);
    ConjugateGradientResult result = conjugateGradients(s, 1e-10, 100);
    EXPECT_EQ(result.status, Status::Converged);
    EXPECT_GT(result.iterations, 0);
    EXPECT_LE(result.residualNorm, 1e-10 * result.rhsNorm);
    EXPECT_DOUBLE_EQ(result.rhsNorm, std::sqrt(s.dotOf(s.b, s.b)));
    std::vector<double> Ax(12, 0.0);
    for (int i = 0; i < 12; i++)
        for (int j = 0; j < 12; j++)
            Ax[i] += s.A[i][j] * s.x[j];
    for (int i = 0; i < 12; i++)
        EXPECT_NEAR(Ax[i], s.b[i], 1e-8 * result.rhsNorm);

    // b = 0: x = 0 at once, no iteration.
    DenseSpace zero = randomDenseSpace(4, rng);
    zero.b.assign(4, 0.0);
    result = conjugateGradients(zero, 1e-10, 100);
    EXPECT_EQ(result.status, Status::Converged);
    EXPECT_EQ(result.iterations, 0);

    // Too few iterations, and a non-finite system: the statuses, and the exchange's messages, the same on every platform.
    s = randomDenseSpace(12, rng);
    result = conjugateGradients(s, 1e-14, 2);
    EXPECT_EQ(result.status, Status::NotConverged);
    EXPECT_EQ(result.iterations, 2);
    const std::string notConverged = conjugateGradientFailure(result, 1e-14);
    EXPECT_EQ(notConverged.rfind("the drag exchange did not converge in 2 iterations (relative residual ", 0), 0u) << notConverged;
    EXPECT_NE(notConverged.find(", tolerance 1e-14)"), std::string::npos) << notConverged;
    s.b[3] = std::nan("");
    result = conjugateGradients(s, 1e-10, 100);
    EXPECT_EQ(result.status, Status::NotFinite);
    EXPECT_EQ(conjugateGradientFailure(result, 1e-10), "the drag exchange produced a non-finite residual; the state is not finite");
}
