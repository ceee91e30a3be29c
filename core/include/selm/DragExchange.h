#ifndef SELM_DRAG_EXCHANGE_H_
#define SELM_DRAG_EXCHANGE_H_

#include "selm/ChannelParameters.h"
#include "selm/SlipResponse.h"
#include <memory>

namespace SELM {

/** The standard normals one exchange consumes; null pointers at zero temperature. */
struct ExchangeNoise {
    const double* particle = nullptr;       ///< 3N: the particle thermal impulse F_thm dt (Eq. 47)
    const double* slipParticle = nullptr;   ///< 3N: implicit exchange only, particle part of the N(0, kT W) sample
    const double* slipFluid = nullptr;      ///< one per face: implicit exchange only, fluid part of that sample
};

/**
 * The drag exchange over one step at fixed particle positions (the O of the BAOAB-type splitting):
 * the Stokes drag -Upsilon (v - Gamma u), the particle thermal force F_thm (covariance 2 kT Upsilon / dt) and
 * the fluid's share -Lambda of both (Eqs. 2-3 and 46-48, written with g_thm = f_thm + Lambda F_thm so that the
 * fluid's own forcing is generated separately). All of it is one impulse dp on the particles:
 *     v' = v + M^-1 dp,   u' = u - rho^-1 P Lambda dp,   so   r' = r + W dp,
 * which conserves the total momentum, and makes the slip r = v - Gamma u an Ornstein-Uhlenbeck process
 * with rate Upsilon W and stationary covariance kT W. Any update of r that keeps N(0, kT W) keeps the joint
 * Gibbs-Boltzmann distribution of (u, v) exactly.
 */
class DragExchange {
public:
    virtual ~DragExchange() = default;
    /** Applies one exchange; coupling holds the kernels at the particles' (midpoint) positions. */
    virtual void apply(const std::vector<double>& inverseMass, std::vector<OpenMM::Vec3>& v, FaceField& u, const ExchangeNoise& noise) = 0;
    /** Iterations of the last solve (0 for a direct update). */
    virtual int lastIterations() const { return 0; }

    static std::unique_ptr<DragExchange> create(const ChannelParameters& p, const KernelCoupling& coupling, PressureProjection& projection);
};

/**
 * The paper's explicit Euler-Maruyama exchange: dp = -x r + sqrt(2 kT x) xi with x = Upsilon dt.
 * Its slip update r' = (I - x W) r + ... is stable only for x lambda_max(W) < 2, and its temperature is too
 * high by about x lambda / 2; it is kept as the reference of the paper.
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
 * The L-stable, equilibrium-exact exchange: with x = Upsilon dt, solve
 *     (I + x W) dp = -x r + sqrt(2 kT x) xi + x s,     s = sqrt(kT) M^-1/2 xi_p + sqrt(kT / (rho h^3)) Gamma P xi_f,
 * by preconditioned conjugate gradients (W is SPD, each product one spread, projection, interpolation).
 * s is a cheap exact sample of N(0, kT W). Then r' = (I + xW)^-1 r + (I + xW)^-1 W (sqrt(2 kT x) xi + x s)
 * has covariance kT W whenever r does: the Gibbs-Boltzmann distribution is kept for any Upsilon and dt.
 * The approximation it makes is in the dynamics only: the slip relaxes by (I + x W)^-1 (implicit Euler)
 * instead of exp(-x W). As x -> 0 it is the Euler-Maruyama exchange; as x -> infinity r' -> s, the
 * strong-coupling limit in which the particle moves with the fluid plus an equilibrium slip.
 */
class ImplicitExchange : public DragExchange {
public:
    ImplicitExchange(const ChannelParameters& p, const KernelCoupling& coupling, PressureProjection& projection);
    void apply(const std::vector<double>& inverseMass, std::vector<OpenMM::Vec3>& v, FaceField& u, const ExchangeNoise& noise) override;
    int lastIterations() const override { return iterations_; }

private:
    const KernelCoupling& coupling_;
    PressureProjection& projection_;
    SlipResponse response_;
    double x_, kT_, density_, cellVolume_, tolerance_;
    int iterations_ = 0;
    std::vector<OpenMM::Vec3> rhs_, impulse_, residual_, precond_, direction_, product_, interpolated_, diagonal_;
    FaceField fluidShare_, directionShare_, whiteFluid_;
};

} // namespace SELM

#endif
