#ifndef SELM_COMPUTE_STEP_BACKEND_H_
#define SELM_COMPUTE_STEP_BACKEND_H_

#include "DeviceXYTransforms.h"
#include "openmm/common/ComputeArray.h"
#include "openmm/common/ComputeContext.h"
#include "openmm/common/ComputeKernel.h"
#include "selm/ChannelTransforms.h"
#include "selm/PressureProjection.h"
#include "selm/StepBackend.h"
#include <array>
#include <deque>
#include <map>
#include <memory>
#include <string>

namespace SELM {

/**
 * The step's primitives on a GPU, written against OpenMM's common compute layer (ComputeContext, ComputeArray,
 * ComputeKernel and the common kernel dialect), so that one source serves every GPU platform: a platform adds its
 * kernel factory and its DeviceXYTransforms. The particles are OpenMM's device arrays (posq, velm and the
 * fixed-point forces, in OpenMM's Precision); the fluid, the spectra, the stencils and the exchange's vectors are
 * double precision on the device (cl_khr_fp64 and 64-bit atomics are needed in every Precision).
 *
 * A step is shaped for a GPU: each pass is one kernel (or two, with an xy transform between), nothing is copied
 * between host and device, the random numbers are drawn where they are used (the core's counter-based streams,
 * portable/PhiloxNormal.h), and the host waits for the device once, at endStep, when it reads the step's report
 * (the checks' counts and how the exchange's solve ended). The implicit exchange's conjugate gradients run a budget
 * of iterations (the most the recent steps took, plus one) with the iteration's decisions taken on the device
 * (kernels/exchange.cc); should it not have converged within the budget, endStep asks for more (ExchangeUnfinished).
 * The state of a step's start is kept (the fluid is written to a second buffer, the particles' arrays are saved by
 * the first pass), so that a refused step leaves that state.
 */
class ComputeStepBackend : public StepBackend {
public:
    /** The device's arrays are the context's; the programs are compiled for the grid and the parameters' kernel. */
    ComputeStepBackend(OpenMM::ComputeContext& context, const DeviceXYTransformsFactory& makeTransforms, const ChannelParameters& parameters,
                       const CoupledParticles& particles);
    ~ComputeStepBackend() override;

    /** Host-device traffic and the device's launches are not the backend's to count; this counts its own waits. */
    std::uint64_t synchronisations() const { return synchronisations_; }

    void configure(const ChannelParameters& parameters) override;
    void setFlow(const ChannelParameters& parameters) override;
    void setSeed(std::uint64_t seed) override { seed_ = seed; }
    void readField(FieldRole field, FaceField& out) override;
    void writeFluid(const FaceField& u) override;
    double squaredNorm(FieldRole field) override;
    void drawEquilibriumFluid(std::uint64_t step, double amplitude) override;
    void completeProfile(StepProfile& p) override {}

    double particleKineticEnergy() override;
    void stepAveragedVelocities(std::vector<OpenMM::Vec3>& out) override;
    void drawEquilibriumVelocities(std::uint64_t step, double kT) override;

    void beginStep(std::uint64_t step) override;
    StepEnd endStep(std::uint64_t step, FieldRole fluid) override;
    void abandonStep() override;
    void finishFluidStep() override {}
    void pauseSteps() override {}
    void runFluidStep(FluidStep& fluidStep, std::uint64_t step, StepProfile& profile) override { fluidStep.advanceFluid(step, profile); }

    void locateAtPositions(StepPoint point, std::uint64_t step) override;
    void applySlipResponse(const std::vector<OpenMM::Vec3>& q, std::vector<OpenMM::Vec3>& out) override;
    double isolatedParticleSlipEigenvalue(const ChannelParameters& parameters, double inverseMass) override;

    void kickToMidpoint(double dt, std::uint64_t step) override;
    void driftToEnd(double dt) override;
    void drawExchangeNoise(std::uint64_t step, bool slipSample, StepProfile& profile) override {}
    void exchangeRightHandSide(double x, double amplitude) override;
    void addEquilibriumSlipSample(double x, double kT, double fluidAmplitude) override;
    void takeRightHandSideAsImpulse() override;
    ConjugateGradientResult solveImpulse(double c, double tolerance, int maxIterations) override;
    int lastSolveIterations() const override { return lastIterations_; }
    void applyImpulse(double inverseDensity) override;

    void drawFluidForcing(std::uint64_t step, StepProfile& profile) override {}
    void generateThermalForcing(FieldRole out, double scale) override;
    void applyFaceLaplacian(FieldRole in, double b, FieldRole out, double a, double flowScale) override;
    void addScaled(FieldRole self, double a, FieldRole x) override;
    void project(FieldRole f) override;
    void solveStokes(StokesSolve solve, FieldRole in, FieldRole out) override;
    void toModes(StokesSolve solve, FieldRole f) override;
    void solveInModes(StokesSolve solve, const ModeRightHandSide& rhs, FieldRole out) override;
    bool forcingInModes() const override { return params_.thermalForcing == ThermalForcingType::Spectral; }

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

    /** The checks' entries of the step's report (device counts; FLAG_ defines of the programs). */
    enum Flag {
        OutsideAtStart,
        OutsideAtMidpoint,
        OutsideAtEnd,
        NotFiniteAtStart,
        NotFiniteAtEnd,
        FluidNotFinite,
        ForceSaturated,
        ImpulseBeyondRange,
        OutsideWhenLocated,
        NumFlags
    };

private:
    struct Kernel;
    struct Stencils {
        OpenMM::ComputeArray index, weight, count, squares;
    };
    void compilePrograms(PeskinKernel::Type kernelType);
    Kernel& kernel(const std::string& name);
    void uploadFactors();
    /** The particles' drag scales and inverse drags by atom, uploaded when they change. */
    void uploadDrags();
    OpenMM::ComputeArray& field(FieldRole role);
    /** The fluid the step reads: this step's copy once a pass has written it, the committed one before. */
    OpenMM::ComputeArray& fluidRead();
    /**
     * Where a pass that writes the fluid writes: within a step its copy (the first such pass of a step reads
     * fluidRead() first), between steps the committed fluid.
     */
    OpenMM::ComputeArray& fluidWrite();
    OpenMM::ComputeArray& fieldWrite(FieldRole role) { return role == FieldRole::Fluid ? fluidWrite() : field(role); }
    OpenMM::ComputeArray& fieldRead(FieldRole role) { return role == FieldRole::Fluid ? fluidRead() : field(role); }
    /** The kernels located at OpenMM's positions (with the forces kept, for the overdamped step), `flag` raised for one outside. */
    void locate(bool keepForces, Flag flag);
    void setPlanesFromHost(const FaceField& f, OpenMM::ComputeArray& out);
    void hostFromPlanes(OpenMM::ComputeArray& in, FaceField& f);
    /** P f in place (with the pressure phi_ left for a gather of P f). */
    void projectInto(OpenMM::ComputeArray& in, OpenMM::ComputeArray& out);
    /** pressure_ <- (-Lc)^+ pressure_ (xy transforms around the mode solves); the conjugate gradients' variant skips a stopped solve and clears the accumulator. */
    void solvePressure(bool forTheSolve);
    /** out += Lambda values at stencils (a cold path: a scale, the spread, the accumulator into out). */
    void spreadSlots(OpenMM::ComputeArray& values, double factor, Stencils& stencils, OpenMM::ComputeArray& out, bool add);
    void uploadByRank(const std::vector<OpenMM::Vec3>& byRank, OpenMM::ComputeArray& bySlot);
    void downloadByRank(OpenMM::ComputeArray& bySlot, std::vector<OpenMM::Vec3>& byRank);
    /** Reads the report (the one wait of a step); throws the core's message for a failed check, restoring the step's start. */
    void readReport();
    void checkReport(std::uint64_t step, StepPoint located);
    [[noreturn]] void refuse(std::uint64_t step);
    void restoreStart();
    void randomArgs(Kernel& k, std::uint64_t step);

    OpenMM::ComputeContext& cc_;
    ChannelParameters params_;
    const ChannelGrid grid_;
    const CoupledParticles& particles_;
    const int numAtoms_, paddedAtoms_;
    std::uint64_t seed_ = 0;
    std::unique_ptr<DeviceXYTransforms> transforms_;
    int numPartials_ = 1, block_ = 128;
    PeskinKernel::Type compiledKernel_;
    std::map<std::string, std::unique_ptr<Kernel>> kernels_;

    // The state and the fields by role; fluid_[committed_] is the committed fluid.
    OpenMM::ComputeArray fluid_[2];
    int committed_ = 0;
    bool inStep_ = false, fluidWritten_ = false;
    std::map<FieldRole, OpenMM::ComputeArray> fields_;
    // The quasi-steady flow shown after a step (quasiSteady_[quasiCommitted_]) and the one a step writes.
    OpenMM::ComputeArray quasiSteady_[2];
    int quasiCommitted_ = 0;
    bool quasiWritten_ = false;
    OpenMM::ComputeArray faceSpectrum_, pressure_, pressureSpectrum_;
    // The solves' factors (ModeStokesSolver, PressureProjection) and the spectral forcing's tables.
    struct ModeFactors {
        OpenMM::ComputeArray kappa2, symbolA, symbolB, horizontal, vertical;
        double alpha = -1.0, beta = -1.0;
    } crankNicolson_, steady_;
    OpenMM::ComputeArray pressureFactors_, forcingLayout_, forcingAmplitude_, synthesis_, zigguratEdges_, zigguratRatios_;

    // The particles: by atom (OpenMM's original order), by slot (OpenMM's current order), and the step's start.
    OpenMM::ComputeArray inverseMass_, coupledRank_, probeVelocities_, savedPosq_, savedCorrection_, savedVelm_;
    // By atom: the drag scales s_i and 1/Upsilon_i (ParticleDrags.h; 1 and 0 for fixed particles), and what was uploaded.
    OpenMM::ComputeArray dragScale_, inverseDrag_;
    std::vector<double> dragScaleHost_, inverseDragHost_;
    OpenMM::ComputeArray kicked_, located_, startForces_, driftDirection_, steadyVelocities_, slotValues_, slotResults_, atomValues_;
    Stencils stencils_, plus_, minus_;
    // The step-averaged velocities by atom: the last step's (averaged_[averagedCommitted_]) and the step's being taken.
    OpenMM::ComputeArray averaged_[2];
    int averagedCommitted_ = 0;
    OpenMM::ComputeArray& stepAveraged() { return averaged_[1 - averagedCommitted_]; }
    // The particles' arrays of the step's start are saved (by kickToMidpoint or moveWithVelocities) and not yet restored.
    bool startSaved_ = false;
    // The exchange: right-hand side, the conjugate gradients' vectors and shares, their partials and scalars.
    OpenMM::ComputeArray rhs_, diagonal_, residual_, precond_, direction_, solution_, product_;
    OpenMM::ComputeArray accumulator_, directionShare_[2], shareFaces_, sharePressure_, spreadScales_;
    OpenMM::ComputeArray rhsPartials_, advancePartials_, productPartials_, maxPartials_, normPartials_, solveState_, solveNorms_, scalars_, report_;
    OpenMM::ComputeArray slipWhite_;
    // The flow's forcing column (ChannelFlow::forcingColumn); the wall moments' records of the committed step and of the
    // step being taken (momentGroups_ slots of a real-space reduction's groups, then the mode kernel's before and after,
    // 4 values each); stale: to be cleared before the next step writes them (configure() came between).
    OpenMM::ComputeArray flowColumn_, wallMoments_[2];
    bool flowActive_ = false;
    int momentGroups_ = 1, momentsCommitted_ = 0;
    std::array<bool, 2> momentsStale_{{false, false}};
    OpenMM::ComputeArray& stepMoments() { return wallMoments_[1 - momentsCommitted_]; }
    bool solving_ = false, solved_ = false;
    int nextIteration_ = 1, lastIterations_ = 0;
    double solveTolerance_ = 0.0;
    int solveMax_ = 0, solveLast_ = 0;
    std::deque<int> recentIterations_;
    std::uint64_t step_ = 0, synchronisations_ = 0;
    std::vector<int> reportHost_, reportZeros_;
    // The host's projection, for the one refusal that needs it before any configuration (isolatedParticleSlipEigenvalue).
    std::unique_ptr<ChannelTransforms> hostTransforms_;
    std::unique_ptr<PressureProjection> hostProjection_;
    std::array<int, 2> solveStateHost_{};
    std::array<double, 2> solveNormsHost_{};
};

} // namespace SELM

#endif
