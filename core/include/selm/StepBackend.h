#ifndef SELM_STEP_BACKEND_H_
#define SELM_STEP_BACKEND_H_

#include "selm/ChannelParameters.h"
#include "selm/ConjugateGradients.h"
#include "selm/CoupledParticles.h"
#include "selm/GridFields.h"
#include "selm/StepProfile.h"
#include "selm/WallShearStress.h"
#include <cstdint>
#include <functional>
#include <memory>
#include <openmm/Vec3.h>
#include <vector>

namespace SELM {

/** Where in a step the particles are checked; StateChecks' messages name it. */
enum class StepPoint { BeforeFirstStep, Start, Midpoint, End, Probe };
const char* describe(StepPoint point);

/** The face fields a backend keeps, each for one use. */
enum class FieldRole {
    Fluid,            ///< the inertial fluid's state
    QuasiSteadyFlow,  ///< the overdamped step's flow of its last step (shown while that scheme runs; never the state)
    FluidIncrement,   ///< Euler-Maruyama: mu Lf u + g, then projected
    RightHandSide,    ///< Crank-Nicolson with a real-space forcing: (rho/dt + mu/2 Lf) u + g
    ThermalForcing,   ///< the step's forcing g in real space
    ForceDensity,     ///< the overdamped step's spread forces (and the thermal drift's terms)
    DriftFlow,        ///< the overdamped step's steady flow of the drift direction's spread
    ProbeFlow         ///< the steady-velocity probe's flow
};

/** The two exact per-mode Stokes solves: (alpha - beta Lf) u + G p = r, D u = 0. */
enum class StokesSolve {
    CrankNicolson,  ///< alpha = rho/dt, beta = mu/2
    Steady          ///< alpha = 0, beta = mu
};

/** How a backend ended a step (endStep). */
enum class StepEnd {
    Done,               ///< checked and committed
    ExchangeUnfinished  ///< the exchange's solve stopped at its iteration budget before converging: continue it and redo the rest
};

/**
 * The primitives a platform implements for the SELM step, which the step's control flow (TimeStepScheme,
 * DragExchange, FluidScheme, SteadyVelocityProbe, ChannelDynamics) is written over once, as ConjugateGradients.h
 * is over its Space. The backend owns the state (fluid, particle scratch, random numbers) and every buffer; the
 * control flow names fields by their use (FieldRole) and calls the passes below, each one fused loop of the
 * method (or a few, where the data force it).
 *
 * Two implementations: HostStepBackend (the Reference and CPU platforms: the core's host classes, threaded over a
 * Parallel team) and the device backend of platforms/common (OpenMM's common compute layer). A device backend runs
 * a pass by enqueueing work and reports what went wrong at endStep(), the step's one synchronisation: the passes
 * of a step before it may find their inputs refused there, and must then leave the state of the step's start.
 *
 * Random numbers are the core's counter-based streams (StepNoise::Stream): normal i of stream s at step n is the
 * same on every backend, so a trajectory is the same on every platform up to round-off.
 */
class StepBackend {
public:
    virtual ~StepBackend() = default;

    // ---- configuration and state -------------------------------------------------------------------------------

    /**
     * Adopts parameters (factors, amplitudes, the particles' drag scales s_i of ParticleDrags.h); called at construction
     * and when they change; the grid is fixed.
     */
    virtual void configure(const ChannelParameters& parameters) = 0;
    /**
     * Adopts the parameters' flow (ChannelFlow): the constant forcing c that the passes below add where their
     * flowScale is not 0 (nothing while the flow is at rest). Called after configure() and when only the flow changes.
     */
    virtual void setFlow(const ChannelParameters& parameters) = 0;
    /** The seed of the random streams (the fluid's initial draw and every step's numbers). */
    virtual void setSeed(std::uint64_t seed) = 0;
    /** A copy of a field (Fluid or QuasiSteadyFlow) on the host, in the grid's storage order. */
    virtual void readField(FieldRole field, FaceField& out) = 0;
    /** Sets the fluid's state as given (no projection). */
    virtual void writeFluid(const FaceField& u) = 0;
    /** Sum over faces of u_f^2 of a field (Fluid or QuasiSteadyFlow). */
    virtual double squaredNorm(FieldRole field) = 0;
    /** u <- amplitude P xi, xi the normals of stream InitialFluid at `step` (amplitude 0: u = 0). */
    virtual void drawEquilibriumFluid(std::uint64_t step, double amplitude) = 0;
    /** The time the backend measured itself (noise, fluid and coupling run where the step's stopwatches do not see them) added to p. */
    virtual void completeProfile(StepProfile& p) = 0;

    // ---- particles ---------------------------------------------------------------------------------------------

    /** sum over coupled particles of m v^2 / 2 (kJ/mol). */
    virtual double particleKineticEnergy() = 0;
    /** (X^{n+1} - X^n)/dt of the last step for every particle of the System (0 for fixed ones). */
    virtual void stepAveragedVelocities(std::vector<OpenMM::Vec3>& out) = 0;
    /** The coupled particles' velocities drawn from Maxwell-Boltzmann at kT, sqrt(kT/m) xi (stream InitialVelocities at `step`). */
    virtual void drawEquilibriumVelocities(std::uint64_t step, double kT) = 0;

    // ---- a step's frame ----------------------------------------------------------------------------------------

    /** A step starts: checks the coupled particles' positions, velocities and forces finite (Error names them). */
    virtual void beginStep(std::uint64_t step) = 0;
    /**
     * A step's end: checks the coupled particles inside the channel and finite, and `fluid` (the field the step
     * left the fluid in) finite; commits the step, or restores its start and throws (StateChecks' messages,
     * conjugateGradientFailure). ExchangeUnfinished asks for the exchange's solve to be continued and the rest of the
     * step to be redone.
     */
    virtual StepEnd endStep(std::uint64_t step, FieldRole fluid) = 0;
    /**
     * A check of the step threw (a refused step): the state of its start is back, the particles' positions, velocities
     * and step-averaged velocities, and the fluid, as if the step had not been taken.
     */
    virtual void abandonStep() = 0;
    /** The fluid step that runFluidStep may have left running is done (what reads or changes the fluid calls it first). */
    virtual void finishFluidStep() = 0;
    /** The caller stops stepping for now (the end of Integrator::step): nothing is left running. */
    virtual void pauseSteps() = 0;
    /** The fluid part of a step: run now, or (a host team) left running beside OpenMM's next forces. */
    struct FluidStep {
        virtual ~FluidStep() = default;
        virtual void advanceFluid(std::uint64_t step, StepProfile& profile) = 0;
    };
    virtual void runFluidStep(FluidStep& fluidStep, std::uint64_t step, StepProfile& profile) = 0;

    // ---- coupling ----------------------------------------------------------------------------------------------

    /** The kernels located at the coupled particles' current positions, each checked inside the channel (at `point`). */
    virtual void locateAtPositions(StepPoint point, std::uint64_t step) = 0;
    /** W q (W = 1/m + Gamma P Gamma^T/(rho h^3)) at the located positions, for vectors of the coupled particles. */
    virtual void applySlipResponse(const std::vector<OpenMM::Vec3>& q, std::vector<OpenMM::Vec3>& out) = 0;
    /** StabilityLimits::isolatedParticleSlipEigenvalue for these parameters' kernel (the explicit exchange's refusal). */
    virtual double isolatedParticleSlipEigenvalue(const ChannelParameters& parameters, double inverseMass) = 0;

    // ---- the inertial splitting (TimeStepScheme.h) --------------------------------------------------------------

    /** B and the first A: v' = v + dt F/m, X_mid = X + dt/2 v', checked at the start and the midpoint; kernels located at X_mid. */
    virtual void kickToMidpoint(double dt, std::uint64_t step) = 0;
    /** The second A: v = v', X = X_mid + dt/2 v', and the step-averaged velocity (v + v')/2. */
    virtual void driftToEnd(double dt) = 0;
    /**
     * The exchange's normals of this step: ParticleImpulse, and with slipSample SlipParticle and SlipFluid. A backend
     * that draws them where they are used does nothing here.
     */
    virtual void drawExchangeNoise(std::uint64_t step, bool slipSample, StepProfile& profile) = 0;
    /**
     * b = -x s_i (v' - Gamma u) + amplitude xi (xi: ParticleImpulse; amplitude 0: none): the Euler-Maruyama impulse in
     * the exchange's symmetric form, S^-1 (-X r + sqrt(2 kT X) xi) with X = x S^2 (DragExchange.h).
     */
    virtual void exchangeRightHandSide(double x, double amplitude) = 0;
    /**
     * b += x s_i s with s = sqrt(kT/m) xi_p + fluidAmplitude Gamma P xi_f (SlipParticle, SlipFluid): an exact sample of
     * N(0, kT W), the backward-Euler exchange's (S^-1 X s).
     */
    virtual void addEquilibriumSlipSample(double x, double kT, double fluidAmplitude) = 0;
    /** The explicit exchange: dp = S b, and its fluid share P Lambda dp. */
    virtual void takeRightHandSideAsImpulse() = 0;
    /**
     * The implicit exchanges: y with (I + c S W S) y = b by preconditioned conjugate gradients (ConjugateGradients.h,
     * the Jacobi diagonal 1 + c s_i^2 (1/m + (2/3) sum w^2/(rho h^3)), portable/ExchangeRule.h), dp = S y, and its
     * fluid share P Lambda dp. A backend may run the iteration to its end (the result is returned) or enqueue a budget
     * of iterations (Status::Pending; endStep then reports the outcome, and after ExchangeUnfinished a second call
     * continues the same solve).
     */
    virtual ConjugateGradientResult solveImpulse(double c, double tolerance, int maxIterations) = 0;
    /** Conjugate-gradient iterations of the last exchange solve (0 for a direct update or none). */
    virtual int lastSolveIterations() const = 0;
    /** v' += dp/m, u -= inverseDensity P Lambda dp. */
    virtual void applyImpulse(double inverseDensity) = 0;

    // ---- fields and solves (FluidScheme.h) ----------------------------------------------------------------------

    /** The fluid's normals of this step (FluidForcing), for the thermal forcing; a backend that draws them where used does nothing. */
    virtual void drawFluidForcing(std::uint64_t step, StepProfile& profile) = 0;
    /** out = scale H xi (the thermal forcing of ThermalForcing.h; xi: FluidForcing) in real space. */
    virtual void generateThermalForcing(FieldRole out, double scale) = 0;
    /** out = a out + b Lf in + flowScale c (c: the flow's forcing, setFlow). */
    virtual void applyFaceLaplacian(FieldRole in, double b, FieldRole out, double a, double flowScale) = 0;
    /** self += a x. */
    virtual void addScaled(FieldRole self, double a, FieldRole x) = 0;
    /** f <- P f. */
    virtual void project(FieldRole f) = 0;
    /** out = the solve of `solve` with right-hand side in (out may be in). */
    virtual void solveStokes(StokesSolve solve, FieldRole in, FieldRole out) = 0;
    /** The xy spectra of f into the solve's mode buffers. */
    virtual void toModes(StokesSolve solve, FieldRole f) = 0;
    /**
     * In the solve's mode buffers: s <- (a + b Lf) s when helmholtz, then s += the thermal forcing's spectra times
     * forcingScale when it is not 0 (xi: FluidForcing), then s += flowScale c (the flow's forcing, in the mean mode);
     * then the solve, transformed back into out. Where momentsBefore (momentsAfter) is not 0, the step's wall
     * moments (recordWallMoments) of the mean mode as it came in (as solved) are recorded, times that scale.
     */
    struct ModeRightHandSide {
        bool helmholtz = false;
        double a = 0.0, b = 0.0;
        double forcingScale = 0.0;
        double flowScale = 0.0;
        double momentsBefore = 0.0, momentsAfter = 0.0;
    };
    virtual void solveInModes(StokesSolve solve, const ModeRightHandSide& rhs, FieldRole out) = 0;
    /** Whether the thermal forcing of the parameters can be added in mode space (solveInModes' forcingScale). */
    virtual bool forcingInModes() const = 0;

    // ---- the wall shear stress (WallShearStress.h) ---------------------------------------------------------------

    /**
     * The step's wall moments of field f (WallShearStress::fieldMoments), times scale, recorded in real space; a step
     * records at most once so, and at most once before and once after in solveInModes, the same records at every step
     * of the same parameters. A backend keeps the records of the step being taken apart from those of the last
     * committed step, as it keeps the fluid, and clears a step's records before it writes them when configure() has
     * come between (other parameters may record elsewhere).
     */
    virtual void recordWallMoments(FieldRole f, double scale) = 0;
    /** The sum of the last committed step's records. */
    virtual WallMoments wallMoments() = 0;

    // ---- the overdamped step (steady-stokes) --------------------------------------------------------------------

    /** The coupled particles' positions and forces at the start kept; kernels located there (checked inside the channel). */
    virtual void locateAtStart(std::uint64_t step) = 0;
    /** ForceDensity = Lambda F at the start. */
    virtual void spreadForces() = 0;
    /**
     * The random finite difference of the thermal drift: W of stream DriftDirection, kernels also located at
     * X +- delta W/2, and ForceDensity += (+-scale W) spread at those positions.
     */
    virtual void locateDriftPairAndSpread(std::uint64_t step, double delta, double scale, StepProfile& profile) = 0;
    /** Velocities = Gamma(X) QuasiSteadyFlow. */
    virtual void interpolateQuasiSteadyFlow() = 0;
    /** DriftFlow = Lambda(X) W. */
    virtual void spreadDriftDirection() = 0;
    /** Velocities += scale (Gamma(X + delta W/2) - Gamma(X - delta W/2)) DriftFlow. */
    virtual void addDriftDifference(double scale) = 0;
    /** X = X_start + dt velocities; the velocities and step-averaged velocities become the velocities. */
    virtual void moveWithVelocities(double dt) = 0;

    // ---- the steady-velocity probe (SteadyVelocityProbe.h) ------------------------------------------------------

    /** ProbeFlow = Lambda F for forces on every particle of the System (fixed ones ignored), at the located kernels. */
    virtual void spreadForces(const std::vector<OpenMM::Vec3>& forces) = 0;
    /** out_i = Gamma ProbeFlow + slip F_i / Upsilon_i (each particle's own drag) for the coupled particles, 0 for fixed ones. */
    virtual void interpolateProbe(const std::vector<OpenMM::Vec3>& forces, double slip, std::vector<OpenMM::Vec3>& out) = 0;
};

/** Makes a platform's backend for the parameters and the coupled particles (which outlive it). */
using StepBackendFactory = std::function<std::unique_ptr<StepBackend>(const ChannelParameters& parameters, const CoupledParticles& particles)>;

} // namespace SELM

#endif
