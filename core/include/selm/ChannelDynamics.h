#ifndef SELM_CHANNEL_DYNAMICS_H_
#define SELM_CHANNEL_DYNAMICS_H_

#include "selm/ChannelParameters.h"
#include "selm/DragExchange.h"
#include "selm/FluidScheme.h"
#include "selm/RandomStream.h"
#include "selm/StepProfile.h"
#include "selm/ThermalForcing.h"
#include <chrono>
#include <cstdint>
#include <iosfwd>
#include <memory>

namespace SELM {

/**
 * Whether step() leaves its fluid step running on a member of the team when it returns, so that it overlaps with
 * OpenMM's forces of the next step (the positions do not depend on it; the results are bit-identical either way).
 */
enum class FluidOverlap {
    Never,
    /**
     * On a team of two threads, when the time between steps (OpenMM's forces), averaged over the last steps, is
     * at least a quarter of the fluid step's run in turn: below that, the hand-overs and the stretches the
     * background member runs alone cost more than the overlap saves (the fluid-only scene on two threads: 10%
     * slower overlapped). With more threads the overlapped fluid step runs on two of them only (Parallel::
     * startBackground), which costs more than the overlap can save unless the forces take much longer.
     */
    WhenItPays,
    Always
};

/** How a platform kernel runs the core: threads, and how FFTW plans are chosen. */
struct Execution {
    int threads = 1;                                                                     ///< 1: serial (the Reference kernel)
    ChannelTransforms::Planning planning = ChannelTransforms::Planning::Deterministic;  ///< Measured, Patient: faster plans, chosen by timing
    FluidOverlap fluidOverlap = FluidOverlap::Never;  ///< with more than one thread
};

/**
 * The SELM time step in a slit channel: fluid state, particles' coupling and the splitting, independent
 * of OpenMM's plumbing (a platform kernel hands it positions, velocities and forces).
 *
 * One step, with F = F(X^n) the conservative (OpenMM) force, on the coupled particles (mass > 0) only:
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
 * Particles of mass 0 are fixed: not coupled and not moved.
 * The second A does not need the fluid step, so it may run in the background (Execution::fluidOverlap) until
 * the next step's exchange, beside OpenMM's forces and that step's B, A and kernel weights.
 *
 * The quasi-steady scheme ("steady-stokes") replaces all of this by Brownian dynamics with the fluid's
 * steady Stokes response; see stepOverdamped() in ChannelDynamics.cpp.
 */
class ChannelDynamics {
public:
    ChannelDynamics(const ChannelParameters& parameters, const std::vector<double>& masses, std::uint64_t seed, const Execution& execution = Execution());
    ~ChannelDynamics();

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
    void finishFluidStep() const;
    /**
     * The caller stops stepping for now (the end of Integrator::step): finishes the fluid step, and the time until
     * the next step is not taken for OpenMM's forces by FluidOverlap::WhenItPays.
     */
    void pauseSteps();

    const FaceField& fluidVelocity() const {
        finishFluidStep();
        return fluid_;
    }
    /** Replaces the fluid velocity by the divergence-free part (P u) of the given field. */
    void setFluidVelocity(const FaceField& u);
    /** Draws the fluid from its equilibrium distribution, u = sqrt(kT / (rho h^3)) P xi. */
    void sampleFluidEquilibrium();
    /** sum over faces of rho h^3 u^2 / 2 (kJ/mol). */
    double fluidKineticEnergy() const;
    /** sum over coupled particles of m v^2 / 2 (kJ/mol). */
    double particleKineticEnergy(const std::vector<OpenMM::Vec3>& velocities) const;

    /**
     * For every particle of the System, the velocity its position moved with over the last step,
     * (X^{n+1} - X^n)/dt, computed without cancellation: (v before + v after the exchange)/2 for the inertial
     * schemes. With the midpoint exchange this, not the kept velocity, is the steady response M F + F/drag.
     */
    const std::vector<OpenMM::Vec3>& stepAveragedVelocities() const { return averagedVelocities_; }

    /** The accumulated step profile, and the transforms executed per step (counts since construction). */
    StepProfile profile() const;
    const ChannelTransforms& transforms() const {
        finishFluidStep();
        return transforms_;
    }

    std::uint64_t stepCount() const { return stepCount_; }
    std::uint64_t seed() const { return random_.seed(); }
    int lastExchangeIterations() const { return exchange_->lastIterations(); }
    const std::vector<int>& coupledParticles() const { return coupled_; }

    /** The explicit exchange's limit drag*dt*lambda_max(W) < 2 for these positions of the coupled particles; throws when exceeded. */
    void checkExplicitExchangeLimit(const std::vector<OpenMM::Vec3>& positions);

    /**
     * The deterministic steady response: for forces on every particle of the System (kJ/mol/nm), the
     * velocities (nm/ps) the coupled particles reach at steady state at these positions, from one steady
     * Stokes solve: Gamma u + F/drag with -mu Lf u + G p = Lambda F, D u = 0 (the grand mobility times F;
     * the slip F/drag is absent in the quasi-steady scheme, whose drag is infinite). Fixed particles get 0.
     * The fluid state is not touched.
     */
    void steadyVelocities(const std::vector<OpenMM::Vec3>& positions, const std::vector<OpenMM::Vec3>& forces, std::vector<OpenMM::Vec3>& velocities);

    /**
     * For a platform kernel that steps the fluid elsewhere (a device): takes over the fluid and the step count it
     * reached as they are (no projection), so that the checkpoint and the queries see them.
     */
    void adoptState(const FaceField& fluid, std::uint64_t stepCount);

    void writeCheckpoint(std::ostream& out) const;
    void readCheckpoint(std::istream& in);

private:
    enum Stream : std::uint32_t { FluidForcing = 0, ParticleImpulse = 1, SlipParticle = 2, SlipFluid = 3, InitialFluid = 10, DriftDirection = 11 };
    void buildSchemes();
    void checkStabilityLimits() const;
    void stepInertial(std::vector<OpenMM::Vec3>& positions, std::vector<OpenMM::Vec3>& velocities, const std::vector<OpenMM::Vec3>& forces);
    void stepOverdamped(std::vector<OpenMM::Vec3>& positions, std::vector<OpenMM::Vec3>& velocities, const std::vector<OpenMM::Vec3>& forces);
    ChannelStokesSolver& steadySolver();
    /** Normals into out, their time added to seconds (the background fluid step keeps its own counters). */
    const ForcingRequest* requestThermalForcing(std::uint64_t step, std::uint32_t stream, double& seconds);
    void fillNormals(std::uint64_t step, std::uint32_t stream, std::vector<double>& out, double& seconds);
    /** The fluid over dt with the thermal forcing of the given step (FluidScheme), after the exchange. */
    void advanceFluid(std::uint64_t step, StepProfile& profile);
    void checkFluidFinite(std::uint64_t step) const;
    bool overlapFluidStep() const;
    void checkInsideChannel(int particle, const OpenMM::Vec3& r, const char* when) const;
    /** The coupled particles' positions and forces into midpoints_ and coupledForces_ (checked inside the channel), kernels located there. */
    void gatherCoupled(const std::vector<OpenMM::Vec3>& positions, const std::vector<OpenMM::Vec3>& forces, const char* when);
    /** fluid_ <- the steady Stokes flow of the force density work_ plus the thermal forcing g (if any). */
    void solveSteadyWithForcing(const ForcingRequest* g);
    void checkFinite(const std::vector<OpenMM::Vec3>& positions, const std::vector<OpenMM::Vec3>& velocities) const;

    Parallel parallel_;
    FluidOverlap fluidOverlap_;
    // What FluidOverlap::WhenItPays decides by: running averages (seconds) of the time between steps (OpenMM's
    // forces; not across pauses) and of the fluid step run in turn.
    struct OverlapTiming {
        void stepStarts();
        void stepEnds();
        void fluidStepTook(double seconds);
        bool pays() const { return fluidStep > 0.0 && betweenSteps >= 0.25 * fluidStep; }
        double betweenSteps = 0.0, fluidStep = 0.0;
        std::chrono::steady_clock::time_point lastEnd;
        bool lastEndValid = false;
    } overlapTiming_;
    ChannelParameters params_;
    ChannelGrid grid_;
    std::vector<int> coupled_;
    std::vector<double> inverseMass_, mass_;
    ChannelTransforms transforms_;
    PressureProjection projection_;
    std::unique_ptr<ThermalForcing> forcing_;
    std::unique_ptr<KernelCoupling> coupling_, couplingPlus_, couplingMinus_;
    std::unique_ptr<FluidScheme> fluidScheme_;
    std::unique_ptr<DragExchange> exchange_;
    std::unique_ptr<ChannelStokesSolver> steady_;
    RandomStream random_;
    std::uint64_t stepCount_ = 0;
    bool explicitLimitChecked_ = false;

    ForcingRequest forcingRequest_{};
    StepProfile profile_, backgroundProfile_;
    double retiredCouplingSeconds_ = 0.0;  // from couplings replaced by setParameters
    FaceField fluid_, thermalForcing_, secondForcing_, work_;
    std::vector<double> fluidNormals_, particleNormals_, slipNormals_, slipFluidNormals_;
    std::vector<OpenMM::Vec3> midpoints_, coupledVelocities_, coupledForces_, interpolated_, shifted_, averagedVelocities_;

    // The fluid step left running by step(): waiting for it changes no state that a caller can see.
    struct FluidStepTask : Parallel::Task {
        void execute(int) override { dynamics->advanceFluid(step, dynamics->backgroundProfile_); }
        ChannelDynamics* dynamics = nullptr;
        std::uint64_t step = 0;
    } fluidStepTask_;
    mutable bool fluidStepRunning_ = false;
};

} // namespace SELM

#endif
