#include "selm/DragExchange.h"
#include <cmath>
#include <openmm/OpenMMException.h>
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

int ImpulseSolver::solve(const std::vector<double>& inverseMass, double c, const std::vector<Vec3>& b, std::vector<Vec3>& dp, FaceField& fluidShare) {
    const std::size_t n = b.size();
    dp.assign(n, Vec3());
    fluidShare.setZero();
    const double rhsNorm = std::sqrt(dot(b, b));
    if (rhsNorm == 0.0)
        return 0;
    diagonal_.resize(n);
    for (std::size_t p = 0; p < n; p++)
        for (int k = 0; k < 3; k++)
            diagonal_[p][k] = jacobiDiagonal(c, inverseMass[p], coupling_.sumSquaredWeights((int) p, k), density_, cellVolume_);
    residual_ = b;
    precond_.resize(n);
    for (std::size_t p = 0; p < n; p++)
        for (int k = 0; k < 3; k++)
            precond_[p][k] = residual_[p][k] / diagonal_[p][k];
    direction_ = precond_;
    double rz = dot(residual_, precond_);
    const int maxIterations = 10000;
    for (int iteration = 1;; iteration++) {
        response_.apply(inverseMass, direction_, product_, directionShare_);
        for (std::size_t p = 0; p < n; p++)
            product_[p] = direction_[p] + product_[p] * c;
        const double alpha = rz / dot(direction_, product_);
        for (std::size_t p = 0; p < n; p++) {
            dp[p] += direction_[p] * alpha;
            residual_[p] -= product_[p] * alpha;
        }
        addScaled(fluidShare, alpha, directionShare_);
        const double residualNorm = std::sqrt(dot(residual_, residual_));
        if (!std::isfinite(residualNorm))
            throw OpenMM::OpenMMException("SELMChannelIntegrator: the drag exchange produced a non-finite residual; the state is not finite");
        if (residualNorm <= tolerance_ * rhsNorm)
            return iteration;
        if (iteration >= maxIterations) {
            std::ostringstream m;
            m << "SELMChannelIntegrator: the drag exchange did not converge in " << maxIterations << " iterations (relative residual "
              << residualNorm / rhsNorm << ", tolerance " << tolerance_ << ")";
            throw OpenMM::OpenMMException(m.str());
        }
        for (std::size_t p = 0; p < n; p++)
            for (int k = 0; k < 3; k++)
                precond_[p][k] = residual_[p][k] / diagonal_[p][k];
        const double rzNew = dot(residual_, precond_);
        const double beta = rzNew / rz;
        rz = rzNew;
        for (std::size_t p = 0; p < n; p++)
            direction_[p] = precond_[p] + direction_[p] * beta;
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
