#ifndef SELM_DRAG_EXCHANGE_H_
#define SELM_DRAG_EXCHANGE_H_

#include "selm/ChannelParameters.h"
#include "selm/ConjugateGradients.h"
#include "selm/SlipResponse.h"
#include <array>
#include <memory>
#include <string>

namespace SELM {

/** The standard normals one exchange consumes; null pointers at zero temperature. */
struct ExchangeNoise {
    const double* particle = nullptr;       ///< 3N: the particle thermal impulse F_thm dt (Eq. 47)
    const double* slipParticle = nullptr;   ///< 3N: backward-Euler exchange only, particle part of an N(0, kT W) sample
    const double* slipFluid = nullptr;      ///< one per face: backward-Euler exchange only, fluid part of that sample
};

/**
 * The drag exchange over one step at fixed particle positions (the O of the BAOAB-type splitting):
 * the Stokes drag -Upsilon (v - Gamma u), the particle thermal force F_thm (covariance 2 kT Upsilon / dt) and
 * the fluid's share -Lambda of both (Eqs. 2-3 and 46-48, written with g_thm = f_thm + Lambda F_thm so that the
 * fluid's own forcing is generated separately). All of it is one impulse dp on the particles:
 *     v' = v + M^-1 dp,   u' = u - rho^-1 P Lambda dp,   so   r' = r + W dp,
 * which conserves the total momentum, and makes the slip r = v - Gamma u an Ornstein-Uhlenbeck process
 * with rate Upsilon W and stationary covariance kT W. Any update of r that keeps N(0, kT W) keeps the joint
 * Gibbs-Boltzmann distribution of (u, v) exactly. With x = Upsilon dt:
 *   explicit        dp = -x r + sqrt(2 kT x) xi                                   (Euler-Maruyama, the paper's)
 *   midpoint        (I + x W / 2) dp = -x r + sqrt(2 kT x) xi                     (implicit midpoint)
 *   backward-euler  (I + x W) dp = -x r + sqrt(2 kT x) xi + x s,  s ~ N(0, kT W)  (L-stable)
 */
class DragExchange {
public:
    virtual ~DragExchange() = default;
    /** Applies one exchange; the coupling holds the kernels at the particles' (midpoint) positions. */
    virtual void apply(const std::vector<double>& inverseMass, std::vector<OpenMM::Vec3>& v, FaceField& u, const ExchangeNoise& noise) = 0;
    /** Iterations of the last solve (0 for a direct update). */
    virtual int lastIterations() const { return 0; }

    static std::unique_ptr<DragExchange> create(const ChannelParameters& p, const KernelCoupling& coupling, PressureProjection& projection);
};

/**
 * The paper's explicit Euler-Maruyama exchange. Its slip update r' = (I - x W) r + ... is stable only for
 * x lambda_max(W) < 2, and its temperature is too high by about x lambda / 2; kept as the paper's reference.
 */
class ExplicitExchange : public DragExchange {
public:
    ExplicitExchange(const ChannelParameters& p, const KernelCoupling& coupling, PressureProjection& projection);
    void apply(const std::vector<double>& inverseMass, std::vector<OpenMM::Vec3>& v, FaceField& u, const ExchangeNoise& noise) override;

private:
    const KernelCoupling& coupling_;
    PressureProjection& projection_;
    double x_, noiseAmplitude_, inverseDensity_;
    std::vector<OpenMM::Vec3> slip_, impulse_;
    FaceField fluidShare_;
};

/**
 * Solves (I + c W) dp = b by conjugate gradients (W is SPD; a product is one spread, one projection and one
 * interpolation), with the Jacobi diagonal 1 + c (1/m + (2/3) sum w^2 / (rho h^3)) as preconditioner (2/3: the
 * share of an isotropic kernel's spread that survives the projection). The fluid share P Lambda dp is
 * accumulated from the search directions' shares, so it costs no extra projection. The iteration is
 * conjugateGradients (ConjugateGradients.h), which the OpenCL kernel runs on its device arrays too; this class
 * gives it the host vectors in the coupling's column order.
 */
class ImpulseSolver {
public:
    ImpulseSolver(const ChannelParameters& p, const KernelCoupling& coupling, PressureProjection& projection);
    /**
     * The preconditioner's entry for one particle and component: 1 + c (1/m + (2/3) sum w^2 / (rho h^3)), given
     * 1/m and sum w^2 (KernelCoupling::sumSquaredWeights).
     */
    static double jacobiDiagonal(double c, double inverseMass, double squaredWeightSum, double density, double cellVolume) {
        return 1.0 + c * (inverseMass + (2.0 / 3.0) * squaredWeightSum / (density * cellVolume));
    }
    /** The iterations a solve may take before it fails. */
    static constexpr int MaxIterations = 10000;
    /**
     * What a failed solve says (a non-finite residual, or no convergence in MaxIterations), the same for every
     * platform: the core throws it as Error, the OpenCL kernel, which runs the same iteration on the device, as
     * OpenMM's exception (both with the integrator's name in front, as users see them).
     */
    static std::string failureMessage(const ConjugateGradientResult& result, double tolerance);
    /** Returns the number of iterations; dp and fluidShare = P Lambda dp are outputs. */
    int solve(const std::vector<double>& inverseMass, double c, const std::vector<OpenMM::Vec3>& b, std::vector<OpenMM::Vec3>& dp, FaceField& fluidShare);

private:
    struct ColumnOrderSpace;  // the conjugate-gradient iteration's vectors and passes (ConjugateGradients.h)
    const KernelCoupling& coupling_;
    SlipResponse response_;
    double density_, cellVolume_, tolerance_;
    // By rank in the coupling's column order.
    std::vector<double> inverseMass_;
    std::vector<OpenMM::Vec3> residual_, precond_, direction_, product_, diagonal_, solution_;
    std::vector<std::array<double, 2>> partialSums_;
    FaceField directionShare_;
};

/**
 * Implicit midpoint (Crank-Nicolson) of the exchange: dp = -x (r + r')/2 + sqrt(2 kT x) xi with r' = r + W dp,
 * i.e. (I + x W/2) dp = -x r + sqrt(2 kT x) xi, one SPD solve and no extra random field. Its slip update is the
 * Cayley transform r' = (I + xW/2)^-1 (I - xW/2) r + (I + xW/2)^-1 W sqrt(2 kT x) xi, which keeps N(0, kT W)
 * exactly for any drag and step. Because the drag acts on the step-averaged slip (r + r')/2, the average
 * particle velocity over a step, which the A half-steps integrate into the positions, is right at steady
 * state: under a constant force the particles drift with exactly Gamma u_Stokes + F/Upsilon (the Stokes
 * solution of the steady problem), and the slip's own diffusion is 2 kT dt / Upsilon. The approximation: for
 * x lambda(W) >> 1 the slip is undamped (its amplification tends to -1), so the kept velocity rings from step to
 * step about the fluid's (its distribution stays exactly Maxwell's). As x -> 0 it is the Euler-Maruyama exchange.
 */
class MidpointExchange : public DragExchange {
public:
    MidpointExchange(const ChannelParameters& p, const KernelCoupling& coupling, PressureProjection& projection);
    void apply(const std::vector<double>& inverseMass, std::vector<OpenMM::Vec3>& v, FaceField& u, const ExchangeNoise& noise) override;
    int lastIterations() const override { return iterations_; }

private:
    const KernelCoupling& coupling_;
    ImpulseSolver solver_;
    double x_, noiseAmplitude_, inverseDensity_;
    int iterations_ = 0;
    std::vector<OpenMM::Vec3> rhs_, impulse_, interpolated_;
    FaceField fluidShare_;
};

/**
 * The L-stable, equilibrium-exact exchange: (I + x W) dp = -x r + sqrt(2 kT x) xi + x s with
 * s = sqrt(kT) M^-1/2 xi_p + sqrt(kT / (rho h^3)) Gamma P xi_f, an exact sample of N(0, kT W). Then
 * r' = (I + xW)^-1 r + (I + xW)^-1 W (sqrt(2 kT x) xi + x s) has covariance kT W whenever r does. The
 * approximation: the slip relaxes by (I + x W)^-1 (implicit Euler) instead of exp(-x W), so it is damped in
 * one step for large x (as x -> infinity, r' -> s, the strong-coupling limit), but the drag acts on the
 * end-of-step slip, and the step-averaged velocity at steady state is too high by dt W F / 2 (positions drift
 * by an extra dt^2 F/(2m) per step). It costs one extra projection (of xi_f) per step.
 */
class BackwardEulerExchange : public DragExchange {
public:
    BackwardEulerExchange(const ChannelParameters& p, const KernelCoupling& coupling, PressureProjection& projection);
    void apply(const std::vector<double>& inverseMass, std::vector<OpenMM::Vec3>& v, FaceField& u, const ExchangeNoise& noise) override;
    int lastIterations() const override { return iterations_; }

private:
    const KernelCoupling& coupling_;
    PressureProjection& projection_;
    ImpulseSolver solver_;
    double x_, kT_, density_, cellVolume_;
    int iterations_ = 0;
    std::vector<OpenMM::Vec3> rhs_, impulse_, interpolated_;
    FaceField fluidShare_, whiteFluid_;
};

} // namespace SELM

#endif
