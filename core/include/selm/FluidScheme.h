#ifndef SELM_FLUID_SCHEME_H_
#define SELM_FLUID_SCHEME_H_

#include "selm/ChannelParameters.h"
#include "selm/StepBackend.h"
#include <memory>

namespace SELM {

/**
 * One step of the fluid on its own, rho du/dt = P (mu Lf u + g), Eq. (25) without the particles (the drag
 * exchange has already moved momentum between particles and fluid). g is the thermal forcing of the step,
 * with covariance 2 kT mu (-Lf) / (h^3 dt) (forcingScale its amplitude, 0 at zero temperature); each scheme asks
 * the backend for it in the space it works in. Written once over the platform's StepBackend.
 */
class FluidScheme {
public:
    virtual ~FluidScheme() = default;
    virtual void advance(StepBackend& backend, double forcingScale) = 0;
    /** Largest stable nu dt / h^2, or infinity for an unconditionally stable scheme. */
    virtual double stabilityLimit() const = 0;

    /** The scheme of the parameters' fluid scheme; none for the quasi-steady scheme, which has no fluid state to advance. */
    static std::unique_ptr<FluidScheme> create(const ChannelParameters& p);
};

/**
 * The paper's Euler-Maruyama step with exact projection, u' = u + dt/rho P (mu Lf u + g). Its stationary
 * covariance is kT/(rho h^3) (1 - dt lambda / 2)^-1 per mode (lambda the eigenvalues of -nu P Lf): the fluid
 * kinetic energy is too high by about 3.3 nu dt / h^2. Stable for nu dt / h^2 <= 1/6.
 */
class EulerMaruyamaFluid : public FluidScheme {
public:
    explicit EulerMaruyamaFluid(const ChannelParameters& p);
    void advance(StepBackend& backend, double forcingScale) override;
    double stabilityLimit() const override { return 1.0 / 6.0; }

private:
    double dtOverRho_, viscosity_;
};

/**
 * Crank-Nicolson with an exact Stokes solve: (rho/dt - mu/2 Lf) u' + G p = (rho/dt + mu/2 Lf) u + g, D u' = 0,
 * solved mode by mode (ModeStokesSolver). On the divergence-free subspace this is the Cayley transform of
 * nu P Lf P, so the equilibrium covariance kT/(rho h^3) P is preserved exactly at every dt and every mode is
 * damped (|amplification| < 1): stable for any step. A forcing with a mode-space form joins the right-hand side
 * there (no extra transforms); another is added in real space, (rho/dt + mu/2 Lf) u + g, before one xy transform.
 */
class CrankNicolsonStokesFluid : public FluidScheme {
public:
    explicit CrankNicolsonStokesFluid(const ChannelParameters& p);
    void advance(StepBackend& backend, double forcingScale) override;
    double stabilityLimit() const override;

private:
    double rhoOverDt_, halfViscosity_;
};

} // namespace SELM

#endif
