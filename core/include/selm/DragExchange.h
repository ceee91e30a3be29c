#ifndef SELM_DRAG_EXCHANGE_H_
#define SELM_DRAG_EXCHANGE_H_

#include "selm/ChannelParameters.h"
#include "selm/CoupledParticles.h"
#include "selm/StepBackend.h"
#include <memory>

namespace SELM {

/**
 * The drag exchange over one step at fixed particle positions (the O of the BAOAB-type splitting):
 * the Stokes drag -Upsilon (v - Gamma u), the particle thermal force F_thm (covariance 2 kT Upsilon / dt) and
 * the fluid's share -Lambda of both (Eqs. 2-3 and 46-48, written with g_thm = f_thm + Lambda F_thm so that the
 * fluid's own forcing is generated separately). All of it is one impulse dp on the particles:
 *     v' = v + M^-1 dp,   u' = u - rho^-1 P Lambda dp,   so   r' = r + W dp,
 * which conserves the total momentum, and makes the slip r = v - Gamma u an Ornstein-Uhlenbeck process
 * with rate Upsilon W and stationary covariance kT W (W = M^-1 + Gamma P Gamma^T / (rho h^3), SlipResponse.h).
 * Any update of r that keeps N(0, kT W) keeps the joint Gibbs-Boltzmann distribution of (u, v) exactly.
 * With X = diag(Upsilon_i dt), each particle's own drag (ParticleDrags.h):
 *   explicit        dp = -X r + sqrt(2 kT X) xi                                   (Euler-Maruyama, the paper's)
 *   midpoint        (I + X W / 2) dp = -X r + sqrt(2 kT X) xi                     (implicit midpoint)
 *   backward-euler  (I + X W) dp = -X r + sqrt(2 kT X) xi + X s,  s ~ N(0, kT W)  (L-stable)
 * Both implicit updates keep N(0, kT W) for any positive diagonal X, whether or not it commutes with W. I + c X W
 * is not symmetric for unequal drags; with X = x S^2 (x = the largest drag times dt, S = diag(s_i), s_i <= 1) and
 * dp = S y it is the symmetric positive definite system
 *     (I + c x S W S) y = S^-1 b = -x S r + sqrt(2 kT x) xi (+ x S s),
 * which the backend's passes solve (StepBackend: the right-hand side S^-1 b, the solve for y, dp = S y). For equal
 * drags S = I exactly and this is the one-drag arithmetic. The kernels are located at the particles' midpoint
 * positions; written once over the platform's StepBackend.
 */
class DragExchange {
public:
    virtual ~DragExchange() = default;
    /** Whether the exchange draws the slip sample's normals (SlipParticle, SlipFluid) besides the impulse's. */
    virtual bool drawsSlipSample() const { return false; }
    /** What needs only the state at the step's midpoint: the right-hand side b. */
    virtual void begin(StepBackend& backend) = 0;
    /**
     * Solves for dp (or, after StepEnd::ExchangeUnfinished, continues the solve) and applies it; throws Error when
     * the solve failed (conjugateGradientFailure).
     */
    virtual void finish(StepBackend& backend) = 0;
    /** Conjugate-gradient iterations of the last solve (0 for the direct update). */
    virtual int lastIterations(const StepBackend& backend) const { return 0; }

    /** The exchange of the parameters' scheme for the coupled particles' drags (x from the largest, ParticleDrags.h). */
    static std::unique_ptr<DragExchange> create(const ChannelParameters& p, const CoupledParticles& particles);
};

/**
 * The paper's explicit Euler-Maruyama exchange. Its slip update r' = (I - W X) r + ... is stable only for
 * lambda_max(X W) = x lambda_max(S W S) < 2, and its temperature is too high by about x lambda / 2; kept as the
 * paper's reference.
 */
class ExplicitExchange : public DragExchange {
public:
    /** drag: the largest of the particles' drags (ParticleDrags::reference). */
    ExplicitExchange(const ChannelParameters& p, double drag);
    void begin(StepBackend& backend) override;
    void finish(StepBackend& backend) override;

private:
    double x_, noiseAmplitude_, inverseDensity_;
};

/** What the implicit exchanges share: the solve of (I + c W) dp = b and the impulse's application. */
class ImplicitExchange : public DragExchange {
public:
    ImplicitExchange(const ChannelParameters& p, double c, double inverseDensity);
    void finish(StepBackend& backend) override;
    int lastIterations(const StepBackend& backend) const override { return solved_ ? backend.lastSolveIterations() : 0; }

private:
    double c_, tolerance_, inverseDensity_;
    bool solved_ = false;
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
class MidpointExchange : public ImplicitExchange {
public:
    MidpointExchange(const ChannelParameters& p, double drag);
    void begin(StepBackend& backend) override;

private:
    double x_, noiseAmplitude_;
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
class BackwardEulerExchange : public ImplicitExchange {
public:
    BackwardEulerExchange(const ChannelParameters& p, double drag);
    bool drawsSlipSample() const override { return true; }
    void begin(StepBackend& backend) override;

private:
    double x_, kT_, fluidAmplitude_;
};

} // namespace SELM

#endif
