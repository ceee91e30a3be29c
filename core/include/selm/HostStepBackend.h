#ifndef SELM_HOST_STEP_BACKEND_H_
#define SELM_HOST_STEP_BACKEND_H_

#include "selm/BackgroundFluidStep.h"
#include "selm/ChannelTransforms.h"
#include "selm/Execution.h"
#include "selm/ImpulseSolver.h"
#include "selm/KernelCoupling.h"
#include "selm/ModeStokesSolver.h"
#include "selm/Parallel.h"
#include "selm/PressureProjection.h"
#include "selm/RandomStream.h"
#include "selm/SteadyStokes.h"
#include "selm/StepBackend.h"
#include "selm/StepNoise.h"
#include "selm/ThermalForcing.h"
#include <memory>

namespace SELM {

/**
 * The step's primitives on the host (the Reference and CPU platforms): the core's classes (KernelCoupling,
 * PressureProjection, ChannelStokesSolver, the ThermalForcing generators, ImpulseSolver), their loops threaded over
 * a Parallel team with results independent of the number of threads, and the fluid step optionally left running
 * beside OpenMM's next forces (BackgroundFluidStep). The particles are OpenMM's own host arrays (bind()).
 */
class HostStepBackend : public StepBackend {
public:
    /** Validates the parameters and the grid's memory estimate before allocating anything. */
    HostStepBackend(const ChannelParameters& parameters, const CoupledParticles& particles, const Execution& execution = Execution());
    ~HostStepBackend() override;

    /** The System's particles: the platform's arrays (every particle), which must outlive their use here. */
    void bind(std::vector<OpenMM::Vec3>& positions, std::vector<OpenMM::Vec3>& velocities, const std::vector<OpenMM::Vec3>& forces);
    /** The size of the thread team. */
    int threads() const { return parallel_.numThreads(); }
    /**
     * What the exact tests reach through (building a step's linear maps column by column): the coupled particles'
     * velocities v' between the kick and the drift, which the exchange changes, and the normals the passes read
     * for a stream, which the draw passes fill.
     */
    std::vector<OpenMM::Vec3>& exchangeVelocities() { return kicked_; }
    std::vector<double>& normals(StepNoise::Stream stream);
    /** The FFTW transforms (for counting and timing them); waits for a fluid step left running. */
    const ChannelTransforms& transforms() const {
        background_.finish();
        return transforms_;
    }

    void configure(const ChannelParameters& parameters) override;
    void setFlow(const ChannelParameters& parameters) override;
    void setSeed(std::uint64_t seed) override { random_.setSeed(seed); }
    void readField(FieldRole field, FaceField& out) override;
    void writeFluid(const FaceField& u) override;
    double squaredNorm(FieldRole field) override;
    void drawEquilibriumFluid(std::uint64_t step, double amplitude) override;
    void completeProfile(StepProfile& p) override;

    double particleKineticEnergy() override;
    void stepAveragedVelocities(std::vector<OpenMM::Vec3>& out) override;
    void drawEquilibriumVelocities(std::uint64_t step, double kT) override;

    void beginStep(std::uint64_t step) override;
    StepEnd endStep(std::uint64_t step, FieldRole fluid) override;
    void abandonStep() override;
    void finishFluidStep() override { background_.finish(); }
    void pauseSteps() override { background_.pause(); }
    void runFluidStep(FluidStep& fluidStep, std::uint64_t step, StepProfile& profile) override;

    void locateAtPositions(StepPoint point, std::uint64_t step) override;
    void applySlipResponse(const std::vector<OpenMM::Vec3>& q, std::vector<OpenMM::Vec3>& out) override;
    double isolatedParticleSlipEigenvalue(const ChannelParameters& parameters, double inverseMass) override;

    void kickToMidpoint(double dt, std::uint64_t step) override;
    void driftToEnd(double dt) override;
    void drawExchangeNoise(std::uint64_t step, bool slipSample, StepProfile& profile) override;
    void exchangeRightHandSide(double x, double amplitude) override;
    void addEquilibriumSlipSample(double x, double kT, double fluidAmplitude) override;
    void takeRightHandSideAsImpulse() override;
    ConjugateGradientResult solveImpulse(double c, double tolerance, int maxIterations) override;
    int lastSolveIterations() const override { return lastIterations_; }
    void applyImpulse(double inverseDensity) override;

    void drawFluidForcing(std::uint64_t step, StepProfile& profile) override;
    void generateThermalForcing(FieldRole out, double scale) override;
    void applyFaceLaplacian(FieldRole in, double b, FieldRole out, double a, double flowScale) override;
    void addScaled(FieldRole self, double a, FieldRole x) override;
    void project(FieldRole f) override;
    void solveStokes(StokesSolve solve, FieldRole in, FieldRole out) override;
    void toModes(StokesSolve solve, FieldRole f) override;
    void solveInModes(StokesSolve solve, const ModeRightHandSide& rhs, FieldRole out) override;
    bool forcingInModes() const override { return forcing_->generatesModes(); }

    void recordWallMoments(FieldRole f, double scale) override;
    WallMoments wallMoments() override;

    void locateAtStart(std::uint64_t step) override;
    void spreadForces() override;
    void locateDriftPairAndSpread(std::uint64_t step, double delta, double scale, StepProfile& profile) override;
    void interpolateQuasiSteadyFlow() override;
    void spreadDriftDirection() override;
    void addDriftDifference(double scale) override;
    void moveWithVelocities(double dt) override;

    void spreadForces(const std::vector<OpenMM::Vec3>& forces) override;
    void interpolateProbe(const std::vector<OpenMM::Vec3>& forces, double slip, std::vector<OpenMM::Vec3>& out) override;

private:
    FaceField& field(FieldRole role);
    /** The fluid a step writes: the second buffer, so that the committed fluid is the state of the step's start until endStep. */
    FaceField& stepFluid() { return fluid_[1 - committed_]; }
    ChannelStokesSolver& solver(StokesSolve solve);
    /** Keeps the coupled particles' positions and velocities of the step's start, which abandonStep restores. */
    void saveStart();
    /** The wall moments' records of the step being taken: the buffer that endStep commits, cleared first after configure(). */
    void targetWallMoments();
    /** A coupling of the kernel, made anew when the kernel changes (its time so far kept for the profile). */
    void renewCoupling(std::unique_ptr<KernelCoupling>& coupling);

    Parallel parallel_;
    ChannelParameters params_;
    const ChannelGrid grid_;
    const CoupledParticles& particles_;
    ChannelTransforms transforms_;
    PressureProjection projection_;
    RandomStream random_;
    StepNoise noise_;
    // The fluid, committed (fluid_[committed_]) and, once a step has written it, the step's (stepFluid()); FieldRole::Fluid
    // is fluid_[current_]. The other fields by role (FieldRole); those a scheme does not use stay empty.
    FaceField fluid_[2];
    int committed_ = 0, current_ = 0;
    // The quasi-steady flow shown after a step (quasiSteadyFlow_[quasiCommitted_]) and the one a step writes.
    FaceField quasiSteadyFlow_[2];
    int quasiCommitted_ = 0;
    bool inStep_ = false, quasiWritten_ = false;
    FaceField fluidIncrement_, rightHandSide_, thermalForcing_, forceDensity_, driftFlow_, probeFlow_;
    SteadyStokes steady_;
    std::unique_ptr<ChannelStokesSolver> crankNicolson_;
    std::unique_ptr<ThermalForcing> forcing_;
    std::vector<double> forcingNormals_;
    // The coupling at the step's positions, and for the thermal drift at X +- delta W/2.
    std::unique_ptr<KernelCoupling> coupling_, couplingPlus_, couplingMinus_;
    double retiredCouplingSeconds_ = 0.0;
    std::unique_ptr<ImpulseSolver> impulseSolver_;
    int lastIterations_ = 0;
    // By coupled particle: the drag scales s_i (empty for equal drags, S = I) and 1/Upsilon_i (ParticleDrags.h).
    std::vector<double> dragScale_, inverseDrag_;

    // OpenMM's arrays of every particle (bind); per coupled particle p the step's own vectors (located_: where coupling_ is located).
    std::vector<OpenMM::Vec3>* positions_ = nullptr;
    std::vector<OpenMM::Vec3>* velocities_ = nullptr;
    const std::vector<OpenMM::Vec3>* forces_ = nullptr;
    // By particle of the System: the last step's step-averaged velocities and those of the step being taken.
    std::vector<OpenMM::Vec3> averaged_, stepAveraged_;
    // The coupled particles' positions and velocities at the step's start (saved: a refused step restores them).
    std::vector<OpenMM::Vec3> startPositions_, startVelocities_;
    bool startSaved_ = false;
    std::uint64_t step_ = 0;
    std::vector<OpenMM::Vec3> located_, kicked_, interpolated_, rhs_, impulse_, startForces_, probeForces_, driftDirection_, shifted_, driftForces_,
        steadyVelocities_;
    std::vector<double> impulseNormals_, slipParticleNormals_, slipFluidNormals_, driftNormals_;
    FaceField fluidShare_, whiteFluid_;
    // The flow's forcing column (ChannelFlow::forcingColumn; empty while at rest).
    std::vector<double> flowColumn_;
    // The wall moments' records (WallShearStress.h), real space, before and after in mode space: the committed step's
    // and the one a step writes (chosen when its fluid step or its quasi-steady solve starts, so that a fluid step left
    // running writes its own step's); stale: to be cleared before the next write (configure() came between).
    std::array<std::array<WallMoments, 3>, 2> wallMoments_{};
    int momentsCommitted_ = 0, momentsTarget_ = 1;
    bool momentsTargeted_ = false;
    std::array<bool, 2> momentsStale_{{false, false}};
    // Last, so destroyed first: it waits for a fluid step still running, which uses the members above.
    BackgroundFluidStep background_;
};

} // namespace SELM

#endif
