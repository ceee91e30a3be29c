#include "selm/ImpulseSolver.h"
#include <algorithm>
#include <array>
#include <cmath>

namespace SELM {

using OpenMM::Vec3;

ImpulseSolver::ImpulseSolver(const ChannelParameters& p, const KernelCoupling& coupling, PressureProjection& projection)
    : coupling_(coupling), response_(coupling, projection, p.fluidDensity), density_(p.fluidDensity), cellVolume_(p.grid.cellVolume()),
      directionShare_(p.grid) {}

namespace {
// Dot products as sums over fixed blocks of particles added in block order, so that they come out the same
// for any number of threads. Each call returns two sums.
constexpr std::size_t SumBlock = 256;
template <class Body>
std::array<double, 2> blockedSums(const Parallel& parallel, std::size_t n, std::vector<std::array<double, 2>>& partial, const Body& body) {
    const std::size_t blocks = (n + SumBlock - 1) / SumBlock;
    partial.resize(blocks);
    parallel.forRange(blocks, [&](std::size_t first, std::size_t last, int) {
        for (std::size_t b = first; b < last; b++)
            partial[b] = body(b * SumBlock, std::min(n, (b + 1) * SumBlock));
    });
    std::array<double, 2> total{0.0, 0.0};
    for (const auto& s : partial) {
        total[0] += s[0];
        total[1] += s[1];
    }
    return total;
}
} // namespace

// The exchange's vectors in the coupling's column order, on the host, with its fused passes (ConjugateGradients.h):
// A = I + c W, M = the Jacobi diagonal.
struct ImpulseSolver::ColumnOrderSpace {
    ImpulseSolver& s;
    const std::vector<double>& inverseMass;
    double c;
    const std::vector<Vec3>& b;
    FaceField& fluidShare;
    const Parallel& parallel;
    const std::vector<int>& order;
    const std::size_t n;

    // b.b as the solve has always taken it (GridFields' dot, before the pass), so that no trajectory changes.
    std::array<double, 2> start() {
        const double bb = dot(b, b);
        if (bb == 0.0)
            return {0.0, 0.0};
        s.inverseMass_.resize(n);
        s.diagonal_.resize(n);
        s.residual_.resize(n);
        s.precond_.resize(n);
        s.direction_.resize(n);
        s.solution_.resize(n);
        const double rz = blockedSums(parallel, n, s.partialSums_, [&](std::size_t begin, std::size_t end) {
            double sum = 0.0;
            for (std::size_t r = begin; r < end; r++) {
                const int p = order[r];
                s.inverseMass_[r] = inverseMass[p];
                s.residual_[r] = b[p];
                s.solution_[r] = Vec3();
                for (int k = 0; k < 3; k++) {
                    s.diagonal_[r][k] = jacobiDiagonal(c, inverseMass[p], s.coupling_.sumSquaredWeights(p, k), s.density_, s.cellVolume_);
                    s.precond_[r][k] = s.residual_[r][k] / s.diagonal_[r][k];
                }
                s.direction_[r] = s.precond_[r];
                sum += s.residual_[r].dot(s.precond_[r]);
            }
            return std::array<double, 2>{sum, 0.0};
        })[0];
        return {rz, bb};
    }

    double applyOperator() {
        s.response_.applyInColumnOrder(s.inverseMass_, s.direction_, s.product_, s.directionShare_);
        return blockedSums(parallel, n, s.partialSums_, [&](std::size_t begin, std::size_t end) {
            double sum = 0.0;
            for (std::size_t r = begin; r < end; r++) {
                s.product_[r] = s.direction_[r] + s.product_[r] * c;
                sum += s.direction_[r].dot(s.product_[r]);
            }
            return std::array<double, 2>{sum, 0.0};
        })[0];
    }

    // The fluid share P Lambda dp follows the solution from the directions' shares, at no extra projection.
    std::array<double, 2> advance(double alpha) {
        const std::array<double, 2> norms = blockedSums(parallel, n, s.partialSums_, [&](std::size_t begin, std::size_t end) {
            std::array<double, 2> sum{0.0, 0.0};
            for (std::size_t r = begin; r < end; r++) {
                s.solution_[r] += s.direction_[r] * alpha;
                s.residual_[r] -= s.product_[r] * alpha;
                for (int k = 0; k < 3; k++)
                    s.precond_[r][k] = s.residual_[r][k] / s.diagonal_[r][k];
                sum[0] += s.residual_[r].dot(s.residual_[r]);
                sum[1] += s.residual_[r].dot(s.precond_[r]);
            }
            return sum;
        });
        addScaled(fluidShare, alpha, s.directionShare_, parallel);
        return norms;
    }

    void newDirection(double beta) {
        parallel.forRange(n, [&](std::size_t begin, std::size_t end, int) {
            for (std::size_t r = begin; r < end; r++)
                s.direction_[r] = s.precond_[r] + s.direction_[r] * beta;
        });
    }
};

ConjugateGradientResult ImpulseSolver::solve(const std::vector<double>& inverseMass, double c, const std::vector<Vec3>& b, std::vector<Vec3>& dp,
                                             FaceField& fluidShare, double tolerance, int maxIterations) {
    const std::size_t n = b.size();
    dp.assign(n, Vec3());
    fluidShare.setZero();
    // The iteration runs in the coupling's column order (KernelCoupling::interpolateInColumnOrder), each thread
    // on its own share of the particles.
    const std::vector<int>& order = coupling_.columnOrder();
    ColumnOrderSpace space{*this, inverseMass, c, b, fluidShare, coupling_.parallel(), order, n};
    const ConjugateGradientResult result = conjugateGradients(space, tolerance, maxIterations);
    if (result.status == ConjugateGradientResult::Status::Converged && result.iterations > 0)
        for (std::size_t r = 0; r < n; r++)
            dp[order[r]] = solution_[r];
    return result;
}

} // namespace SELM
