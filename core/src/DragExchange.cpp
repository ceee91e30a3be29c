#include "selm/DragExchange.h"
#include <cmath>
#include <openmm/OpenMMException.h>
#include <sstream>

namespace SELM {

using OpenMM::Vec3;

namespace {
double dotv(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
    double s = 0.0;
    for (std::size_t i = 0; i < a.size(); i++)
        s += a[i].dot(b[i]);
    return s;
}
Vec3 normal3(const double* xi, std::size_t p) { return Vec3(xi[3 * p], xi[3 * p + 1], xi[3 * p + 2]); }
} // namespace

std::unique_ptr<DragExchange> DragExchange::create(const ChannelParameters& p, const KernelCoupling& coupling, PressureProjection& projection) {
    if (p.exchangeScheme == ExchangeSchemeType::Explicit)
        return std::make_unique<ExplicitExchange>(p, coupling, projection);
    return std::make_unique<ImplicitExchange>(p, coupling, projection);
}

ExplicitExchange::ExplicitExchange(const ChannelParameters& p, const KernelCoupling& coupling, PressureProjection& projection)
    : coupling_(coupling), projection_(projection), x_(p.drag * p.timeStep), noiseAmplitude_(std::sqrt(2.0 * p.kT() * p.drag * p.timeStep)),
      inverseDensity_(1.0 / p.fluidDensity), fluidShare_(p.grid) {}

void ExplicitExchange::apply(const std::vector<double>& inverseMass, std::vector<Vec3>& v, FaceField& u, const ExchangeNoise& noise) {
    const std::size_t n = v.size();
    if (n == 0)
        return;
    coupling_.interpolate(u, slip_);
    impulse_.resize(n);
    for (std::size_t p = 0; p < n; p++) {
        impulse_[p] = (v[p] - slip_[p]) * (-x_);
        if (noise.particle != nullptr)
            impulse_[p] += normal3(noise.particle, p) * noiseAmplitude_;
        v[p] += impulse_[p] * inverseMass[p];
    }
    fluidShare_.setZero();
    coupling_.spread(impulse_, fluidShare_);
    projection_.project(fluidShare_);
    addScaled(u, -inverseDensity_, fluidShare_);
}

ImplicitExchange::ImplicitExchange(const ChannelParameters& p, const KernelCoupling& coupling, PressureProjection& projection)
    : coupling_(coupling), projection_(projection), response_(coupling, projection, p.fluidDensity), x_(p.drag * p.timeStep), kT_(p.kT()),
      density_(p.fluidDensity), cellVolume_(p.grid.cellVolume()), tolerance_(p.exchangeTolerance), fluidShare_(p.grid), directionShare_(p.grid),
      whiteFluid_(p.grid) {}

void ImplicitExchange::apply(const std::vector<double>& inverseMass, std::vector<Vec3>& v, FaceField& u, const ExchangeNoise& noise) {
    const std::size_t n = v.size();
    iterations_ = 0;
    if (n == 0)
        return;
    // Right-hand side -x r + sqrt(2 kT x) xi + x s.
    coupling_.interpolate(u, interpolated_);
    rhs_.resize(n);
    for (std::size_t p = 0; p < n; p++)
        rhs_[p] = (v[p] - interpolated_[p]) * (-x_);
    if (noise.particle != nullptr) {
        unpack(noise.slipFluid, whiteFluid_);
        projection_.project(whiteFluid_);
        coupling_.interpolate(whiteFluid_, interpolated_);
        const double fluidAmplitude = std::sqrt(kT_ / (density_ * cellVolume_));
        const double impulseAmplitude = std::sqrt(2.0 * kT_ * x_);
        for (std::size_t p = 0; p < n; p++) {
            const Vec3 s = normal3(noise.slipParticle, p) * std::sqrt(kT_ * inverseMass[p]) + interpolated_[p] * fluidAmplitude;
            rhs_[p] += normal3(noise.particle, p) * impulseAmplitude + s * x_;
        }
    }
    // Preconditioned CG on (I + x W) dp = rhs, with the Jacobi diagonal 1 + x (1/m + (2/3) sum w^2 / (rho h^3)),
    // (2/3: the share of an isotropic kernel's spread that survives the projection). The fluid share
    // P Lambda dp is accumulated from the directions' shares, so no extra projection is needed.
    impulse_.assign(n, Vec3());
    residual_ = rhs_;
    fluidShare_.setZero();
    const double rhsNorm = std::sqrt(dotv(rhs_, rhs_));
    if (rhsNorm > 0.0) {
        std::vector<Vec3>& diagonal = diagonal_;
        diagonal.resize(n);
        for (std::size_t p = 0; p < n; p++)
            for (int c = 0; c < 3; c++)
                diagonal[p][c] = 1.0 + x_ * (inverseMass[p] + (2.0 / 3.0) * coupling_.sumSquaredWeights((int) p, c) / (density_ * cellVolume_));
        precond_.resize(n);
        for (std::size_t p = 0; p < n; p++)
            for (int c = 0; c < 3; c++)
                precond_[p][c] = residual_[p][c] / diagonal[p][c];
        direction_ = precond_;
        double rz = dotv(residual_, precond_);
        const int maxIterations = 10000;
        while (true) {
            response_.apply(inverseMass, direction_, product_, directionShare_);
            for (std::size_t p = 0; p < n; p++)
                product_[p] = direction_[p] + product_[p] * x_;
            const double alpha = rz / dotv(direction_, product_);
            for (std::size_t p = 0; p < n; p++) {
                impulse_[p] += direction_[p] * alpha;
                residual_[p] -= product_[p] * alpha;
            }
            addScaled(fluidShare_, alpha, directionShare_);
            iterations_++;
            const double residualNorm = std::sqrt(dotv(residual_, residual_));
            if (!std::isfinite(residualNorm))
                throw OpenMM::OpenMMException("SELMChannelIntegrator: the implicit drag exchange produced a non-finite residual; the state is not finite");
            if (residualNorm <= tolerance_ * rhsNorm)
                break;
            if (iterations_ >= maxIterations) {
                std::ostringstream m;
                m << "SELMChannelIntegrator: the implicit drag exchange did not converge in " << maxIterations << " iterations (relative residual "
                  << residualNorm / rhsNorm << ", tolerance " << tolerance_ << ")";
                throw OpenMM::OpenMMException(m.str());
            }
            for (std::size_t p = 0; p < n; p++)
                for (int c = 0; c < 3; c++)
                    precond_[p][c] = residual_[p][c] / diagonal[p][c];
            const double rzNew = dotv(residual_, precond_);
            const double beta = rzNew / rz;
            rz = rzNew;
            for (std::size_t p = 0; p < n; p++)
                direction_[p] = precond_[p] + direction_[p] * beta;
        }
    }
    for (std::size_t p = 0; p < n; p++)
        v[p] += impulse_[p] * inverseMass[p];
    addScaled(u, -1.0 / density_, fluidShare_);
}

} // namespace SELM
