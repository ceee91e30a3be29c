#include "selm/DragExchange.h"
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

int ImpulseSolver::solve(const std::vector<double>& inverseMass, double c, const std::vector<Vec3>& b, std::vector<Vec3>& dp, FaceField& fluidShare) {
    const std::size_t n = b.size();
    dp.assign(n, Vec3());
    fluidShare.setZero();
    const double rhsNorm = std::sqrt(dot(b, b));
    if (rhsNorm == 0.0)
        return 0;
    // The iteration runs in the coupling's column order (KernelCoupling::interpolateInColumnOrder), each thread
    // on its own share of the particles.
    const Parallel& parallel = coupling_.parallel();
    const std::vector<int>& order = coupling_.columnOrder();
    inverseMass_.resize(n);
    diagonal_.resize(n);
    residual_.resize(n);
    precond_.resize(n);
    direction_.resize(n);
    solution_.resize(n);
    double rz = blockedSums(parallel, n, partialSums_, [&](std::size_t begin, std::size_t end) {
        double sum = 0.0;
        for (std::size_t r = begin; r < end; r++) {
            const int p = order[r];
            inverseMass_[r] = inverseMass[p];
            residual_[r] = b[p];
            solution_[r] = Vec3();
            for (int k = 0; k < 3; k++) {
                diagonal_[r][k] = jacobiDiagonal(c, inverseMass[p], coupling_.sumSquaredWeights(p, k), density_, cellVolume_);
                precond_[r][k] = residual_[r][k] / diagonal_[r][k];
            }
            direction_[r] = precond_[r];
            sum += residual_[r].dot(precond_[r]);
        }
        return std::array<double, 2>{sum, 0.0};
    })[0];
    const int maxIterations = 10000;
    for (int iteration = 1;; iteration++) {
        response_.applyInColumnOrder(inverseMass_, direction_, product_, directionShare_);
        const double curvature = blockedSums(parallel, n, partialSums_, [&](std::size_t begin, std::size_t end) {
            double sum = 0.0;
            for (std::size_t r = begin; r < end; r++) {
                product_[r] = direction_[r] + product_[r] * c;
                sum += direction_[r].dot(product_[r]);
            }
            return std::array<double, 2>{sum, 0.0};
        })[0];
        const double alpha = rz / curvature;
        const std::array<double, 2> norms = blockedSums(parallel, n, partialSums_, [&](std::size_t begin, std::size_t end) {
            std::array<double, 2> sum{0.0, 0.0};
            for (std::size_t r = begin; r < end; r++) {
                solution_[r] += direction_[r] * alpha;
                residual_[r] -= product_[r] * alpha;
                for (int k = 0; k < 3; k++)
                    precond_[r][k] = residual_[r][k] / diagonal_[r][k];
                sum[0] += residual_[r].dot(residual_[r]);
                sum[1] += residual_[r].dot(precond_[r]);
            }
            return sum;
        });
        addScaled(fluidShare, alpha, directionShare_, parallel);
        const double residualNorm = std::sqrt(norms[0]);
        if (!std::isfinite(residualNorm))
            throw Error("the drag exchange produced a non-finite residual; the state is not finite");
        if (residualNorm <= tolerance_ * rhsNorm) {
            for (std::size_t r = 0; r < n; r++)
                dp[order[r]] = solution_[r];
            return iteration;
        }
        if (iteration >= maxIterations) {
            std::ostringstream m;
            m << "the drag exchange did not converge in " << maxIterations << " iterations (relative residual "
              << residualNorm / rhsNorm << ", tolerance " << tolerance_ << ")";
            throw Error(m.str());
        }
        const double beta = norms[1] / rz;
        rz = norms[1];
        parallel.forRange(n, [&](std::size_t begin, std::size_t end, int) {
            for (std::size_t r = begin; r < end; r++)
                direction_[r] = precond_[r] + direction_[r] * beta;
        });
    }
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
