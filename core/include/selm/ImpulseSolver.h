#ifndef SELM_IMPULSE_SOLVER_H_
#define SELM_IMPULSE_SOLVER_H_

#include "selm/ChannelParameters.h"
#include "selm/ConjugateGradients.h"
#include "selm/SlipResponse.h"
#include "selm/portable/ExchangeRule.h"
#include <array>
#include <vector>

namespace SELM {

/**
 * Solves (I + c S W S) y = b by conjugate gradients and returns dp = S y (W is SPD; a product is one spread, one
 * projection and one interpolation; S = diag(s_i) are the particles' drag scales, ParticleDrags.h, so that the
 * system stays symmetric for unequal drags), with the Jacobi diagonal 1 + c s_i^2 (1/m + (2/3) sum w^2 / (rho h^3))
 * as preconditioner (2/3: the share of an isotropic kernel's spread that survives the projection). Every
 * eigenvalue is at least 1, so |y - y*| <= tolerance |b| whatever the drags. The fluid share P Lambda dp is
 * accumulated from the search directions' shares, so it costs no extra projection. The iteration is
 * conjugateGradients (ConjugateGradients.h) on the host vectors in the coupling's column order: the host backend's
 * StepBackend::solveImpulse.
 */
class ImpulseSolver {
public:
    ImpulseSolver(const ChannelParameters& p, const KernelCoupling& coupling, PressureProjection& projection);
    /**
     * The preconditioner's entry for one particle and component: 1 + c (1/m + (2/3) sum w^2 / (rho h^3)), given
     * 1/m and sum w^2 (KernelCoupling::sumSquaredWeights).
     */
    static double jacobiDiagonal(double c, double inverseMass, double squaredWeightSum, double density, double cellVolume) {
        return selmJacobiDiagonal(c, inverseMass, squaredWeightSum, density, cellVolume);
    }
    /** The iterations a solve may take before it fails. */
    static constexpr int MaxIterations = 10000;
    /**
     * dp and fluidShare = P Lambda dp are outputs (both 0 for b = 0), to a relative residual `tolerance` within
     * maxIterations; a failure is returned, not thrown. dragScale: s_i by particle, or empty for S = I (equal drags:
     * then no product with S is formed).
     */
    ConjugateGradientResult solve(const std::vector<double>& inverseMass, const std::vector<double>& dragScale, double c, const std::vector<OpenMM::Vec3>& b,
                                  std::vector<OpenMM::Vec3>& dp, FaceField& fluidShare, double tolerance, int maxIterations = MaxIterations);

private:
    struct ColumnOrderSpace;  // the conjugate-gradient iteration's vectors and passes (ConjugateGradients.h)
    const KernelCoupling& coupling_;
    SlipResponse response_;
    double density_, cellVolume_;
    // By rank in the coupling's column order.
    std::vector<double> inverseMass_, dragScale_;
    std::vector<OpenMM::Vec3> residual_, precond_, direction_, scaledDirection_, product_, diagonal_, solution_;
    std::vector<std::array<double, 2>> partialSums_;
    FaceField directionShare_;
};

} // namespace SELM

#endif
