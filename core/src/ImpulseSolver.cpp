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
// A = I + c S W S, M = the Jacobi diagonal. With S = I (scaled false) the products with S are left out, not taken with 1.
struct ImpulseSolver::ColumnOrderSpace {
    ImpulseSolver& s;
    const std::vector<double>& inverseMass;
    const std::vector<double>& dragScale;
    const bool scaled;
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
        s.dragScale_.resize(scaled ? n : 0);
        s.scaledDirection_.resize(scaled ? n : 0);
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
                    const double squares = s.coupling_.sumSquaredWeights(p, k);
                    s.diagonal_[r][k] = scaled ? selmScaledJacobiDiagonal(c, dragScale[p], inverseMass[p], squares, s.density_, s.cellVolume_)
                                               : jacobiDiagonal(c, inverseMass[p], squares, s.density_, s.cellVolume_);
                    s.precond_[r][k] = s.residual_[r][k] / s.diagonal_[r][k];
                }
                s.direction_[r] = s.precond_[r];
                if (scaled) {
                    s.dragScale_[r] = dragScale[p];
                    s.scaledDirection_[r] = s.direction_[r] * dragScale[p];
                }
                sum += s.residual_[r].dot(s.precond_[r]);
            }
            return std::array<double, 2>{sum, 0.0};
        })[0];
        return {rz, bb};
    }

    // The share of the spread S d, which the fluid share follows.
    double applyOperator() {
        s.response_.applyInColumnOrder(s.inverseMass_, scaled ? s.scaledDirection_ : s.direction_, s.product_, s.directionShare_);
        return blockedSums(parallel, n, s.partialSums_, [&](std::size_t begin, std::size_t end) {
            double sum = 0.0;
            for (std::size_t r = begin; r < end; r++) {
                s.product_[r] = s.direction_[r] + s.product_[r] * (scaled ? c * s.dragScale_[r] : c);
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
            for (std::size_t r = begin; r < end; r++) {
                s.direction_[r] = s.precond_[r] + s.direction_[r] * beta;
                if (scaled)
                    s.scaledDirection_[r] = s.direction_[r] * s.dragScale_[r];
            }
        });
    }
};

ConjugateGradientResult ImpulseSolver::solve(const std::vector<double>& inverseMass, const std::vector<double>& dragScale, double c, const std::vector<Vec3>& b,
                                             std::vector<Vec3>& dp, FaceField& fluidShare, double tolerance, int maxIterations) {
    const std::size_t n = b.size();
    dp.assign(n, Vec3());
    fluidShare.setZero();
    // The iteration runs in the coupling's column order (KernelCoupling::interpolateInColumnOrder), each thread
    // on its own share of the particles.
    const std::vector<int>& order = coupling_.columnOrder();
    const bool scaled = !dragScale.empty();
    ColumnOrderSpace space{*this, inverseMass, dragScale, scaled, c, b, fluidShare, coupling_.parallel(), order, n};
    const ConjugateGradientResult result = conjugateGradients(space, tolerance, maxIterations);
    if (result.status == ConjugateGradientResult::Status::Converged && result.iterations > 0)
        for (std::size_t r = 0; r < n; r++)
            dp[order[r]] = scaled ? solution_[r] * dragScale_[r] : solution_[r];
    return result;
}

} // namespace SELM
