#ifndef SELM_CHANNEL_DYNAMICS_H_
#define SELM_CHANNEL_DYNAMICS_H_

#include "selm/ChannelParameters.h"
#include "selm/CoupledParticles.h"
#include "selm/StepBackend.h"
#include "selm/StepProfile.h"
#include "selm/TimeStepScheme.h"
#include <cstdint>
#include <iosfwd>
#include <memory>

namespace SELM {

/**
 * The SELM dynamics in a slit channel, the same on every platform: the time-step scheme of the parameters
 * (TimeStepScheme: the inertial splitting, or the overdamped step of "steady-stokes"), the step count and seed,
 * the refusals of parameters, the step profile, checkpoints and the steady-velocity probe, over the platform's
 * StepBackend, which holds the state (the fluid, the particles' scratch, the random streams) and runs the passes.
 * Particles of mass 0 are fixed: not coupled and not moved.
 *
 * The quasi-steady scheme's flow is not a state of the inertial fluid (its kinetic energy per mode is far from
 * kT/2, larger for the slow modes), so it is kept apart (FieldRole::QuasiSteadyFlow): fluidVelocity() shows it
 * while that scheme runs, but checkpoints carry the fluid's own state, and leaving the scheme after steps of it
 * redraws the fluid from equilibrium at the current temperature (exact: at equilibrium the fluid is independent of
 * the particles), and the particles' velocities from Maxwell-Boltzmann (the quasi-steady scheme reports
 * (X^{n+1} - X^n)/dt, a Brownian displacement over dt, which as a velocity is far hotter than kT/m).
 */
class ChannelDynamics {
public:
    /** The backend is made by `makeBackend` for the validated parameters and the coupled particles (masses > 0). */
    ChannelDynamics(const ChannelParameters& parameters, const std::vector<double>& masses, std::uint64_t seed, const StepBackendFactory& makeBackend);

    /** Adopts new parameters, rebuilding only the parts that depend on what changed; the grid cannot change. */
    void setParameters(const ChannelParameters& parameters);
    const ChannelParameters& parameters() const { return params_; }

    /**
     * Advances one step of the particles the backend holds (forces F(X^n) computed). A host backend may leave the
     * fluid part of the step running when it returns (see finishFluidStep()).
     */
    void step();

    /**
     * Waits for a fluid step that step() left running and checks that its result is finite. Every member that
     * reads or changes the fluid, the parameters or the profile calls it first; a caller that hands the core's
     * threads to other work (OpenMM's) calls it when the steps are done.
     */
    void finishFluidStep() const { backend_->finishFluidStep(); }
    /**
     * The caller stops stepping for now (the end of Integrator::step): finishes the fluid step, and the time until
     * the next step is not taken for OpenMM's forces (FluidOverlap::WhenItPays).
     */
    void pauseSteps() { backend_->pauseSteps(); }

    /** The fluid's state, or under the quasi-steady scheme, once it has stepped, the steady flow of its last step. */
    FaceField fluidVelocity() const;
    /** Replaces the fluid velocity by the divergence-free part (P u) of the given field; refuses non-finite values. */
    void setFluidVelocity(const FaceField& u);
    /** Draws the fluid from its equilibrium distribution, u = sqrt(kT / (rho h^3)) P xi. */
    void sampleFluidEquilibrium();
    /** sum over faces of rho h^3 u^2 / 2 (kJ/mol) of the field fluidVelocity() shows. */
    double fluidKineticEnergy() const;
    /** sum over coupled particles of m v^2 / 2 (kJ/mol). */
    double particleKineticEnergy() const { return backend_->particleKineticEnergy(); }

    /**
     * For every particle of the System, the velocity its position moved with over the last step,
     * (X^{n+1} - X^n)/dt, computed without cancellation: (v before + v after the exchange)/2 for the inertial
     * schemes. With the midpoint exchange this, not the kept velocity, is the steady response M F + F/drag.
     */
    void stepAveragedVelocities(std::vector<OpenMM::Vec3>& out) const { backend_->stepAveragedVelocities(out); }

    /** The accumulated step profile. */
    StepProfile profile() const;

    std::uint64_t stepCount() const { return stepCount_; }
    std::uint64_t seed() const { return seed_; }
    int lastExchangeIterations() const { return scheme_->lastExchangeIterations(*backend_); }

    /**
     * The tangential force per area (kJ/mol/nm^3) the fluid exerted on the lower and the upper wall over the last step
     * (WallShearStress.h; z = 0); zero before the first step and after readCheckpoint until a step is taken.
     */
    void wallShearStress(OpenMM::Vec3& lower, OpenMM::Vec3& upper) const;

    /** The steady velocities for forces at the current positions (SteadyVelocityProbe); the fluid state is not touched. */
    void steadyVelocities(const std::vector<OpenMM::Vec3>& forces, std::vector<OpenMM::Vec3>& velocities);

    /**
     * The state in the ChannelCheckpoint format, with the flow's settings (ChannelFlow) and the particles' own drags
     * (parameters().particleDrags), which reading adopts.
     */
    void writeCheckpoint(std::ostream& out) const;
    /** Reads a checkpoint; its particle drags (none from a version 2 block) replace the parameters'. */
    void readCheckpoint(std::istream& in);

    StepBackend& backend() { return *backend_; }
    const StepBackend& backend() const { return *backend_; }
    const CoupledParticles& particles() const { return particles_; }

private:
    void buildSchemes();
    FieldRole shownField() const { return showsQuasiSteadyFlow_ ? FieldRole::QuasiSteadyFlow : FieldRole::Fluid; }

    ChannelParameters params_;
    CoupledParticles particles_;
    std::size_t numParticles_;  // the System's, coupled or fixed (the range of a particle drag's index)
    std::uint64_t seed_;
    std::unique_ptr<StepBackend> backend_;
    std::unique_ptr<TimeStepScheme> scheme_;
    bool showsQuasiSteadyFlow_ = false;  // fluidVelocity() shows QuasiSteadyFlow (set by a quasi-steady step)
    std::uint64_t stepCount_ = 0;
    StepProfile profile_;
    // The parameters of the last step taken, for its wall shear stress (none since construction or a checkpoint: unset).
    ChannelParameters stressParameters_;
    bool stressShown_ = false;
};

} // namespace SELM

#endif
