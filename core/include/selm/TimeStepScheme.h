#ifndef SELM_TIME_STEP_SCHEME_H_
#define SELM_TIME_STEP_SCHEME_H_

#include "selm/ChannelParameters.h"
#include "selm/CoupledParticles.h"
#include "selm/DragExchange.h"
#include "selm/FluidScheme.h"
#include "selm/StepBackend.h"
#include "selm/StepProfile.h"
#include <cstdint>
#include <memory>

namespace SELM {

/**
 * One time step of the coupled particles and the fluid, written once over the platform's StepBackend; the two
 * families are the inertial splitting and the overdamped step. A step ends with StepBackend::endStep, which checks
 * it and commits it (or restores the step's start and throws).
 */
class TimeStepScheme {
public:
    virtual ~TimeStepScheme() = default;
    /** Advances one step, number `step` (the random streams' counter). */
    virtual void step(StepBackend& backend, std::uint64_t step, StepProfile& profile) = 0;
    /** Conjugate-gradient iterations of the last exchange (0 for a direct update or none). */
    virtual int lastExchangeIterations(const StepBackend& backend) const { return 0; }
    /** The field that shows the fluid after a step of this scheme. */
    virtual FieldRole shownFluid() const = 0;

    /** The scheme of the parameters' fluid scheme: OverdampedStokesStep for "steady-stokes", InertialSplitting otherwise. */
    static std::unique_ptr<TimeStepScheme> create(const ChannelParameters& parameters, const CoupledParticles& particles);
};

/**
 * The inertial splitting. One step, with F = F(X^n) the conservative (OpenMM) force, on the coupled particles only:
 *   B  v <- v + dt F / m                     the force acts on the particles only; the exchange hands
 *                                            it on to the fluid (spreading it as well would count it twice)
 *   A  X <- X + dt/2 v
 *   O  exchange over dt at these midpoint positions (DragExchange), then the fluid over dt (FluidScheme)
 *   A  X <- X + dt/2 v
 * This is BAOAB with the two half kicks of consecutive steps merged (OpenMM's LangevinMiddleIntegrator
 * layout); the velocity it keeps is the one after O. With an equilibrium-keeping exchange and the
 * Crank-Nicolson fluid, a harmonic trap has <X^2> = kT/K exactly at every stable dt (omega0 dt < 2), the
 * fluid kinetic energy is exact, and the kept velocity has <v^2> = kT/m exactly as well (the full-step
 * velocity of BAOAB would have kT/m (1 - omega0^2 dt^2 / 4)).
 * The second A does not need the fluid step, so a host backend may leave the fluid step running until the next
 * step's exchange, beside OpenMM's forces and that step's B, A and kernel weights (BackgroundFluidStep). A device
 * backend may stop the exchange's solve at a budget of iterations and learn only at endStep that it needs more:
 * then the solve continues and the rest of the step is done again.
 */
class InertialSplitting : public TimeStepScheme, private StepBackend::FluidStep {
public:
    InertialSplitting(const ChannelParameters& parameters, const CoupledParticles& particles);
    void step(StepBackend& backend, std::uint64_t step, StepProfile& profile) override;
    int lastExchangeIterations(const StepBackend& backend) const override { return exchange_->lastIterations(backend); }
    FieldRole shownFluid() const override { return FieldRole::Fluid; }

private:
    /** The fluid over dt with the thermal forcing of the given step (FluidScheme), after the exchange. */
    void advanceFluid(std::uint64_t step, StepProfile& profile) override;
    /** The explicit exchange's limit for the configuration at the start of the first step; throws when exceeded. */
    void checkExplicitExchangeLimit(StepBackend& backend, std::uint64_t step);

    const ChannelParameters parameters_;
    const CoupledParticles& particles_;
    const std::size_t numCoupled_;
    std::unique_ptr<FluidScheme> fluidScheme_;
    std::unique_ptr<DragExchange> exchange_;
    double forcingScale_;
    StepBackend* backend_ = nullptr;  // during a step, for advanceFluid
    bool explicitLimitChecked_ = false;
};

/**
 * Quasi-steady (overdamped) Stokes: fluid inertia and particle inertia are neglected and the drag is
 * infinite (no slip, no excess mass), so the particles move with the interpolated steady Stokes flow
 *     dX = Gamma u dt,   -mu Lf u + G p = Lambda F + g,  D u = 0,
 * Euler-Maruyama in time. With g the same fluctuation-dissipation forcing as the inertial fluid
 * (covariance 2 kT mu (-Lf)/(h^3 dt)), Gamma u dt has covariance exactly 2 kT M dt with
 * M = Gamma (-mu P Lf P)^+ Lambda. Near a wall M depends on position, and Brownian dynamics needs the
 * thermal drift kT div M, which a plain Euler step misses. It is supplied by a random finite difference
 * (Delong et al. 2014): with W standard normal and a small delta,
 *     kT div M = E[(kT/delta) (Gamma(X + delta W/2) - Gamma(X - delta W/2)) S Lambda(X) W]
 *              + E[(kT/delta) Gamma(X) S (Lambda(X + delta W/2) - Lambda(X - delta W/2)) W],
 * the second term rides along in the main solve, so a step costs two steady solves. The step is first
 * order weak; the force is F(X^n) as OpenMM computes it. Velocities reported are (X^{n+1} - X^n)/dt.
 */
class OverdampedStokesStep : public TimeStepScheme {
public:
    /** Omitted: a plain Euler step without kT div M, only for the test that shows what it misses. */
    enum class ThermalDrift { RandomFiniteDifference, Omitted };
    OverdampedStokesStep(const ChannelParameters& parameters, const CoupledParticles& particles, ThermalDrift drift = ThermalDrift::RandomFiniteDifference);
    void step(StepBackend& backend, std::uint64_t step, StepProfile& profile) override;
    FieldRole shownFluid() const override { return FieldRole::QuasiSteadyFlow; }

private:
    /** QuasiSteadyFlow <- the steady Stokes flow of ForceDensity plus the thermal forcing (forcingScale 0: none). */
    void solveSteadyWithForcing(StepBackend& backend);

    const ChannelParameters parameters_;
    const std::size_t numCoupled_;
    ThermalDrift drift_;
    double forcingScale_;
};

} // namespace SELM

#endif
