#ifndef SELM_TIME_STEP_SCHEME_H_
#define SELM_TIME_STEP_SCHEME_H_

#include "selm/BackgroundFluidStep.h"
#include "selm/ChannelParameters.h"
#include "selm/CoupledParticles.h"
#include "selm/DragExchange.h"
#include "selm/FluidScheme.h"
#include "selm/KernelCoupling.h"
#include "selm/SteadyStokes.h"
#include "selm/StepNoise.h"
#include "selm/StepProfile.h"
#include <cstdint>
#include <memory>
#include <openmm/Vec3.h>
#include <vector>

namespace SELM {

/** What a time-step scheme works with; ChannelDynamics owns all of it and keeps it alive while the scheme lives. */
struct SchemeParts {
    const ChannelParameters& parameters;
    const CoupledParticles& particles;
    const Parallel& parallel;
    const ChannelTransforms& transforms;
    PressureProjection& projection;
    KernelCoupling& coupling;  ///< located by the scheme at the positions where the step couples
    SteadyStokes& steady;
    const StepNoise& noise;
    FaceField& fluid;           ///< the inertial fluid's state
    FaceField& quasiSteadyFlow; ///< the overdamped step's flow of its last step (never the fluid's state: see ChannelDynamics)
    BackgroundFluidStep& background;
};

/** One time step of the coupled particles and the fluid; the two families are the inertial splitting and the overdamped step. */
class TimeStepScheme {
public:
    virtual ~TimeStepScheme() = default;
    /**
     * Advances one step, number `step` (the random streams' counter). positions and velocities hold every particle of
     * the System, forces F(X^n); averagedVelocities receives (X^{n+1} - X^n)/dt of the coupled particles.
     */
    virtual void step(std::uint64_t step, std::vector<OpenMM::Vec3>& positions, std::vector<OpenMM::Vec3>& velocities,
                      const std::vector<OpenMM::Vec3>& forces, std::vector<OpenMM::Vec3>& averagedVelocities, StepProfile& profile) = 0;
    /** Conjugate-gradient iterations of the last exchange (0 for a direct update or none). */
    virtual int lastExchangeIterations() const { return 0; }
    /** Seconds in the couplings the scheme owns itself (SchemeParts::coupling is counted by its owner). */
    virtual double couplingSeconds() const { return 0.0; }

    /** The scheme of the parameters' fluid scheme: OverdampedStokesStep for "steady-stokes", InertialSplitting otherwise. */
    static std::unique_ptr<TimeStepScheme> create(const SchemeParts& parts);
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
 * The second A does not need the fluid step, so it may run in the background (BackgroundFluidStep) until
 * the next step's exchange, beside OpenMM's forces and that step's B, A and kernel weights.
 */
class InertialSplitting : public TimeStepScheme, private BackgroundFluidStep::FluidStep {
public:
    explicit InertialSplitting(const SchemeParts& parts);
    void step(std::uint64_t step, std::vector<OpenMM::Vec3>& positions, std::vector<OpenMM::Vec3>& velocities, const std::vector<OpenMM::Vec3>& forces,
              std::vector<OpenMM::Vec3>& averagedVelocities, StepProfile& profile) override;
    int lastExchangeIterations() const override { return exchange_->lastIterations(); }

private:
    /** The fluid over dt with the thermal forcing of the given step (FluidScheme), after the exchange. */
    void advanceFluid(std::uint64_t step, StepProfile& profile) override;
    /** The explicit exchange's limit for the configuration at the start of the first step; throws when exceeded. */
    void checkExplicitExchangeLimit(std::uint64_t step, const std::vector<OpenMM::Vec3>& positions);

    SchemeParts parts_;
    std::unique_ptr<FluidScheme> fluidScheme_;
    std::unique_ptr<DragExchange> exchange_;
    ThermalForcingDraw fluidForcing_;
    bool explicitLimitChecked_ = false;
    std::vector<double> impulseNormals_, slipParticleNormals_, slipFluidNormals_;
    std::vector<OpenMM::Vec3> midpoints_, velocities_;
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
    explicit OverdampedStokesStep(const SchemeParts& parts, ThermalDrift drift = ThermalDrift::RandomFiniteDifference);
    void step(std::uint64_t step, std::vector<OpenMM::Vec3>& positions, std::vector<OpenMM::Vec3>& velocities, const std::vector<OpenMM::Vec3>& forces,
              std::vector<OpenMM::Vec3>& averagedVelocities, StepProfile& profile) override;
    double couplingSeconds() const override { return couplingPlus_.seconds() + couplingMinus_.seconds(); }

private:
    /** quasiSteadyFlow <- the steady Stokes flow of the force density forceDensity_ plus the thermal forcing g (if any). */
    void solveSteadyWithForcing(const ForcingRequest* g);

    SchemeParts parts_;
    ThermalDrift drift_;
    ThermalForcingDraw fluidForcing_;
    KernelCoupling couplingPlus_, couplingMinus_;  // at X + delta W/2 and X - delta W/2
    FaceField forceDensity_, thermalForcing_, driftFlow_;
    std::vector<double> driftNormals_;
    std::vector<OpenMM::Vec3> startPositions_, forces_, driftDirection_, shiftedPositions_, driftForces_, interpolated_, velocities_;
};

} // namespace SELM

#endif
