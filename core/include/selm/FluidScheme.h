#ifndef SELM_FLUID_SCHEME_H_
#define SELM_FLUID_SCHEME_H_

#include "selm/ChannelParameters.h"
#include "selm/ModeStokesSolver.h"
#include "selm/PressureProjection.h"
#include "selm/ThermalForcing.h"
#include <memory>

namespace SELM {

/** The thermal forcing of one fluid step: scale * H normals from the generator (absent at zero temperature). */
struct ForcingRequest {
    ThermalForcing* generator;
    const double* normals;
    double scale;
};

/**
 * One step of the fluid on its own, rho du/dt = P (mu Lf u + g), Eq. (25) without the particles (the drag
 * exchange has already moved momentum between particles and fluid). g is the thermal forcing of the step,
 * with covariance 2 kT mu (-Lf) / (h^3 dt), or absent at zero temperature; each scheme asks the generator for
 * it in the space it works in.
 */
class FluidScheme {
public:
    virtual ~FluidScheme() = default;
    virtual void advance(FaceField& u, const ForcingRequest* forcing) = 0;
    /** Largest stable nu dt / h^2, or infinity for an unconditionally stable scheme. */
    virtual double stabilityLimit() const = 0;

    static std::unique_ptr<FluidScheme> create(const ChannelParameters& p, const ChannelTransforms& transforms, PressureProjection& projection,
                                               const Parallel& parallel = Parallel::serial());
};

/**
 * The paper's Euler-Maruyama step with exact projection, u' = u + dt/rho P (mu Lf u + g). Its stationary
 * covariance is kT/(rho h^3) (1 - dt lambda / 2)^-1 per mode (lambda the eigenvalues of -nu P Lf): the fluid
 * kinetic energy is too high by about 3.3 nu dt / h^2. Stable for nu dt / h^2 <= 1/6.
 */
class EulerMaruyamaFluid : public FluidScheme {
public:
    EulerMaruyamaFluid(const ChannelParameters& p, PressureProjection& projection, const Parallel& parallel = Parallel::serial());
    void advance(FaceField& u, const ForcingRequest* forcing) override;
    double stabilityLimit() const override { return 1.0 / 6.0; }

private:
    ChannelGrid grid_;
    double dtOverRho_, viscosity_;
    PressureProjection& projection_;
    const Parallel& parallel_;
    FaceField work_, forcing_;
};

/**
 * Crank-Nicolson with an exact Stokes solve: (rho/dt - mu/2 Lf) u' + G p = (rho/dt + mu/2 Lf) u + g, D u' = 0,
 * solved mode by mode (ModeStokesSolver). On the divergence-free subspace this is the Cayley transform of
 * nu P Lf P, so the equilibrium covariance kT/(rho h^3) P is preserved exactly at every dt and every mode is
 * damped (|amplification| < 1): stable for any step.
 */
class CrankNicolsonStokesFluid : public FluidScheme {
public:
    CrankNicolsonStokesFluid(const ChannelParameters& p, const ChannelTransforms& transforms, const Parallel& parallel = Parallel::serial());
    void advance(FaceField& u, const ForcingRequest* forcing) override;
    double stabilityLimit() const override;

private:
    ChannelGrid grid_;
    const Parallel& parallel_;
    double rhoOverDt_, halfViscosity_;
    ChannelStokesSolver solver_;
    FaceField scratch_;
};

} // namespace SELM

#endif
