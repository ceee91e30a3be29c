#include "selm/DragExchange.h"
#include "selm/ConjugateGradients.h"
#include "selm/Error.h"
#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

namespace SELM {

using OpenMM::Vec3;

namespace {
Vec3 normal3(const double* xi, std::size_t p) { return Vec3(xi[3 * p], xi[3 * p + 1], xi[3 * p + 2]); }

// The Euler-Maruyama impulse -x r + sqrt(2 kT x) xi of the drag and the particle noise (the explicit exchange's
// update, and the midpoint exchange's right-hand side); slip receives Gamma u on the way.
void eulerMaruyamaImpulse(const KernelCoupling& coupling, double x, double noiseAmplitude, const std::vector<Vec3>& v, const FaceField& u,
                          const ExchangeNoise& noise, std::vector<Vec3>& slip, std::vector<Vec3>& impulse) {
    coupling.interpolate(u, slip);
    impulse.resize(v.size());
    for (std::size_t p = 0; p < v.size(); p++) {
        impulse[p] = (v[p] - slip[p]) * (-x);
        if (noise.particle != nullptr)
            impulse[p] += normal3(noise.particle, p) * noiseAmplitude;
    }
}

// v += M^-1 dp and u -= rho^-1 P Lambda dp: the impulse and its equal and opposite share.
void applyImpulse(const std::vector<double>& inverseMass, const std::vector<Vec3>& dp, const FaceField& fluidShare, double inverseDensity,
                  std::vector<Vec3>& v, FaceField& u) {
    for (std::size_t p = 0; p < v.size(); p++)
        v[p] += dp[p] * inverseMass[p];
    addScaled(u, -inverseDensity, fluidShare);
}
} // namespace

std::unique_ptr<DragExchange> DragExchange::create(const ChannelParameters& p, const KernelCoupling& coupling, PressureProjection& projection) {
    if (p.exchangeScheme == ExchangeSchemeType::Explicit)
        return std::make_unique<ExplicitExchange>(p, coupling, projection);
    if (p.exchangeScheme == ExchangeSchemeType::BackwardEuler)
        return std::make_unique<BackwardEulerExchange>(p, coupling, projection);
    return std::make_unique<MidpointExchange>(p, coupling, projection);
}

ExplicitExchange::ExplicitExchange(const ChannelParameters& p, const KernelCoupling& coupling, PressureProjection& projection)
    : coupling_(coupling), projection_(projection), x_(p.drag * p.timeStep), noiseAmplitude_(std::sqrt(2.0 * p.kT() * p.drag * p.timeStep)),
      inverseDensity_(1.0 / p.fluidDensity), fluidShare_(p.grid) {}

void ExplicitExchange::apply(const std::vector<double>& inverseMass, std::vector<Vec3>& v, FaceField& u, const ExchangeNoise& noise) {
    const std::size_t n = v.size();
    if (n == 0)
        return;
    eulerMaruyamaImpulse(coupling_, x_, noiseAmplitude_, v, u, noise, slip_, impulse_);
    fluidShare_.setZero();
    coupling_.spread(impulse_, fluidShare_);
    projection_.project(fluidShare_);
    applyImpulse(inverseMass, impulse_, fluidShare_, inverseDensity_, v, u);
}

ImpulseSolver::ImpulseSolver(const ChannelParameters& p, const KernelCoupling& coupling, PressureProjection& projection)
    : coupling_(coupling), response_(coupling, projection, p.fluidDensity), density_(p.fluidDensity), cellVolume_(p.grid.cellVolume()),
      tolerance_(p.exchangeTolerance), directionShare_(p.grid) {}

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

std::string ImpulseSolver::failureMessage(const ConjugateGradientResult& result, double tolerance) {
    if (result.status == ConjugateGradientResult::Status::NotFinite)
        return "the drag exchange produced a non-finite residual; the state is not finite";
    std::ostringstream m;
    m << "the drag exchange did not converge in " << result.iterations << " iterations (relative residual " << result.residualNorm / result.rhsNorm
      << ", tolerance " << tolerance << ")";
    return m.str();
}

int ImpulseSolver::solve(const std::vector<double>& inverseMass, double c, const std::vector<Vec3>& b, std::vector<Vec3>& dp, FaceField& fluidShare) {
    const std::size_t n = b.size();
    dp.assign(n, Vec3());
    fluidShare.setZero();
    // The iteration runs in the coupling's column order (KernelCoupling::interpolateInColumnOrder), each thread
    // on its own share of the particles.
    const std::vector<int>& order = coupling_.columnOrder();
    ColumnOrderSpace space{*this, inverseMass, c, b, fluidShare, coupling_.parallel(), order, n};
    const ConjugateGradientResult result = conjugateGradients(space, tolerance_, MaxIterations);
    if (result.status != ConjugateGradientResult::Status::Converged)
        throw Error(failureMessage(result, tolerance_));
    if (result.iterations > 0)
        for (std::size_t r = 0; r < n; r++)
            dp[order[r]] = solution_[r];
    return result.iterations;
}

MidpointExchange::MidpointExchange(const ChannelParameters& p, const KernelCoupling& coupling, PressureProjection& projection)
    : coupling_(coupling), solver_(p, coupling, projection), x_(p.drag * p.timeStep), noiseAmplitude_(std::sqrt(2.0 * p.kT() * p.drag * p.timeStep)),
      inverseDensity_(1.0 / p.fluidDensity), fluidShare_(p.grid) {}

void MidpointExchange::apply(const std::vector<double>& inverseMass, std::vector<Vec3>& v, FaceField& u, const ExchangeNoise& noise) {
    const std::size_t n = v.size();
    iterations_ = 0;
    if (n == 0)
        return;
    eulerMaruyamaImpulse(coupling_, x_, noiseAmplitude_, v, u, noise, interpolated_, rhs_);
    iterations_ = solver_.solve(inverseMass, 0.5 * x_, rhs_, impulse_, fluidShare_);
    applyImpulse(inverseMass, impulse_, fluidShare_, inverseDensity_, v, u);
}

BackwardEulerExchange::BackwardEulerExchange(const ChannelParameters& p, const KernelCoupling& coupling, PressureProjection& projection)
    : coupling_(coupling), projection_(projection), solver_(p, coupling, projection), x_(p.drag * p.timeStep), kT_(p.kT()), density_(p.fluidDensity),
      cellVolume_(p.grid.cellVolume()), fluidShare_(p.grid), whiteFluid_(p.grid) {}

void BackwardEulerExchange::apply(const std::vector<double>& inverseMass, std::vector<Vec3>& v, FaceField& u, const ExchangeNoise& noise) {
    const std::size_t n = v.size();
    iterations_ = 0;
    if (n == 0)
        return;
    eulerMaruyamaImpulse(coupling_, x_, std::sqrt(2.0 * kT_ * x_), v, u, noise, interpolated_, rhs_);
    if (noise.particle != nullptr) {
        unpack(noise.slipFluid, whiteFluid_);
        projection_.project(whiteFluid_);
        coupling_.interpolate(whiteFluid_, interpolated_);
        // The equilibrium slip's sample s (particle and fluid parts), which the backward-Euler update needs besides the impulse.
        const double fluidAmplitude = std::sqrt(kT_ / (density_ * cellVolume_));
        for (std::size_t p = 0; p < n; p++) {
            const Vec3 s = normal3(noise.slipParticle, p) * std::sqrt(kT_ * inverseMass[p]) + interpolated_[p] * fluidAmplitude;
            rhs_[p] += s * x_;
        }
    }
    iterations_ = solver_.solve(inverseMass, x_, rhs_, impulse_, fluidShare_);
    applyImpulse(inverseMass, impulse_, fluidShare_, 1.0 / density_, v, u);
}

} // namespace SELM
