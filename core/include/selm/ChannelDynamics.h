#ifndef SELM_CHANNEL_DYNAMICS_H_
#define SELM_CHANNEL_DYNAMICS_H_

#include "selm/BackgroundFluidStep.h"
#include "selm/ChannelParameters.h"
#include "selm/CoupledParticles.h"
#include "selm/Execution.h"
#include "selm/RandomStream.h"
#include "selm/SteadyStokes.h"
#include "selm/SteadyVelocityProbe.h"
#include "selm/StepNoise.h"
#include "selm/StepProfile.h"
#include "selm/TimeStepScheme.h"
#include <cstdint>
#include <iosfwd>
#include <memory>

namespace SELM {

/**
 * The SELM dynamics in a slit channel, independent of OpenMM's plumbing (a platform kernel hands it positions,
 * velocities and forces): the fluid state and the random state, the time-step scheme of the parameters
 * (TimeStepScheme: the inertial splitting, or the overdamped step of "steady-stokes"), the checks that stop a
 * run gone wrong, the step profile, checkpoints and the steady-velocity probe. Particles of mass 0 are fixed:
 * not coupled and not moved.
 *
 * The quasi-steady scheme's flow is not a state of the inertial fluid (its kinetic energy per mode is far from
 * kT/2, larger for the slow modes), so it is kept apart (quasiSteadyFlow_): fluidVelocity() shows it while that
 * scheme runs, but checkpoints carry the fluid's own state, and leaving the scheme after steps of it redraws the
 * fluid from equilibrium at the current temperature (exact: at equilibrium the fluid is independent of the
 * particles). The particles keep their velocities, (X^{n+1} - X^n)/dt of the last quasi-steady step, as when a
 * quasi-steady checkpoint is loaded into an inertial Context: OpenMM's State velocities are the caller's
 * (setVelocitiesToTemperature draws Maxwell's, as after any change of integrator), and the exchange relaxes any
 * velocity to the fluid's within a few drag times m/drag.
 */
class ChannelDynamics {
public:
    ChannelDynamics(const ChannelParameters& parameters, const std::vector<double>& masses, std::uint64_t seed, const Execution& execution = Execution());

    /** Adopts new parameters, rebuilding only the parts that depend on what changed; the grid cannot change. */
    void setParameters(const ChannelParameters& parameters);
    const ChannelParameters& parameters() const { return params_; }

    /**
     * Advances one step. positions and velocities hold every particle of the System, forces F(X^n). With
     * Execution::fluidOverlap the fluid part of the step may still be running when it returns (see
     * finishFluidStep()).
     */
    void step(std::vector<OpenMM::Vec3>& positions, std::vector<OpenMM::Vec3>& velocities, const std::vector<OpenMM::Vec3>& forces);

    /**
     * Waits for a fluid step that step() left running and checks that its result is finite. Every member that
     * reads or changes the fluid, the parameters or the profile calls it first; a caller that hands the core's
     * threads to other work (OpenMM's) calls it when the steps are done.
     */
    void finishFluidStep() const { background_.finish(); }
    /**
     * The caller stops stepping for now (the end of Integrator::step): finishes the fluid step, and the time until
     * the next step is not taken for OpenMM's forces by FluidOverlap::WhenItPays.
     */
    void pauseSteps() { background_.pause(); }

    /** The fluid's state, or under the quasi-steady scheme, once it has stepped, the steady flow of its last step. */
    const FaceField& fluidVelocity() const {
        finishFluidStep();
        return visibleFluid();
    }
    /** Replaces the fluid velocity by the divergence-free part (P u) of the given field; refuses non-finite values. */
    void setFluidVelocity(const FaceField& u);
    /** Draws the fluid from its equilibrium distribution, u = sqrt(kT / (rho h^3)) P xi. */
    void sampleFluidEquilibrium();
    /** sum over faces of rho h^3 u^2 / 2 (kJ/mol). */
    double fluidKineticEnergy() const;
    /** sum over coupled particles of m v^2 / 2 (kJ/mol). */
    double particleKineticEnergy(const std::vector<OpenMM::Vec3>& velocities) const { return particles_.kineticEnergy(velocities); }

    /**
     * For every particle of the System, the velocity its position moved with over the last step,
     * (X^{n+1} - X^n)/dt, computed without cancellation: (v before + v after the exchange)/2 for the inertial
     * schemes. With the midpoint exchange this, not the kept velocity, is the steady response M F + F/drag.
     */
    const std::vector<OpenMM::Vec3>& stepAveragedVelocities() const { return averagedVelocities_; }

    /** The accumulated step profile, and the transforms executed per step (counts since construction). */
    StepProfile profile() const;
    /** The size of the thread team the step runs on. */
    int threads() const { return parallel_.numThreads(); }
    const ChannelTransforms& transforms() const {
        finishFluidStep();
        return transforms_;
    }

    std::uint64_t stepCount() const { return stepCount_; }
    std::uint64_t seed() const { return random_.seed(); }
    int lastExchangeIterations() const { return scheme_->lastExchangeIterations(); }

    /** The steady velocities for forces at these positions (SteadyVelocityProbe); the fluid state is not touched. */
    void steadyVelocities(const std::vector<OpenMM::Vec3>& positions, const std::vector<OpenMM::Vec3>& forces, std::vector<OpenMM::Vec3>& velocities);

    /**
     * For a platform kernel that steps the fluid elsewhere (a device): takes over the fluid and the step count it
     * reached as they are (no projection), so that the checkpoint and the queries see them.
     */
    void adoptState(const FaceField& fluid, std::uint64_t stepCount);

    /** The state in the ChannelCheckpoint format. */
    void writeCheckpoint(std::ostream& out) const;
    void readCheckpoint(std::istream& in);

private:
    void buildSchemes();
    const FaceField& visibleFluid() const { return showsQuasiSteadyFlow_ ? quasiSteadyFlow_ : fluid_; }

    Parallel parallel_;
    ChannelParameters params_;
    ChannelGrid grid_;
    ChannelTransforms transforms_;
    PressureProjection projection_;
    CoupledParticles particles_;
    RandomStream random_;
    StepNoise noise_;
    FaceField fluid_;
    FaceField quasiSteadyFlow_;          // sized while the quasi-steady scheme is in use
    bool showsQuasiSteadyFlow_ = false;  // fluidVelocity() shows quasiSteadyFlow_ (set by a quasi-steady step)
    SteadyStokes steady_;
    std::unique_ptr<KernelCoupling> coupling_;
    std::unique_ptr<TimeStepScheme> scheme_;
    std::unique_ptr<SteadyVelocityProbe> probe_;
    std::uint64_t stepCount_ = 0;
    StepProfile profile_;
    double retiredCouplingSeconds_ = 0.0;  // from couplings and schemes replaced by setParameters
    std::vector<OpenMM::Vec3> averagedVelocities_;
    // Last, so destroyed first: it waits for a fluid step still running, which uses the members above.
    BackgroundFluidStep background_;
};

} // namespace SELM

#endif
