#include "ComputeStepBackend.h"
#include "SELMDeviceSources.h"
#include "openmm/OpenMMException.h"
#include "openmm/common/ComputeVectorTypes.h"
#include "openmm/common/ContextSelector.h"
#include "selm/ConjugateGradients.h"
#include "selm/Error.h"
#include "selm/ImpulseSolver.h"
#include "selm/ModeStokesSolver.h"
#include "selm/ParticleDrags.h"
#include "selm/PressureProjection.h"
#include "selm/RandomStream.h"
#include "selm/SpectralThermalForcing.h"
#include "selm/StabilityLimits.h"
#include "selm/StateChecks.h"
#include "selm/StepNoise.h"
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace SELM {

using OpenMM::ArrayInterface;
using OpenMM::ComputeArray;
using OpenMM::mm_double2;
using OpenMM::mm_double4;
using OpenMM::mm_float4;
using OpenMM::Vec3;

namespace {

std::string exact(double x) {
    std::ostringstream s;
    s << std::scientific << std::setprecision(17) << x;
    return "((double) " + s.str() + ")";
}

/** The device programs, each its sources in order: the portable definitions, the libraries it uses, its kernels. */
struct Program {
    std::vector<const char*> sources;
    std::vector<const char*> kernels;
};

std::vector<Program> programs() {
    using namespace DeviceSources;
    const std::vector<const char*> base = {portable, philoxNormal, conjugateGradientRule, wallLevers, reduction, layout};
    auto with = [&](std::vector<const char*> extra) {
        std::vector<const char*> all = base;
        all.insert(all.end(), extra.begin(), extra.end());
        return all;
    };
    const std::vector<const char*> coupled = {peskinWeights, stencilRule, exchangeRule, stencils, coupling, slots};
    std::vector<const char*> particleSources = coupled, exchangeSources = coupled, couplingSources = coupled;
    particleSources.push_back(particles);
    exchangeSources.push_back(exchange);
    couplingSources.push_back(couplingKernels);
    return {
        {with({fields}),
         {"divergence", "addGradient", "applyFaceLaplacian", "addScaled", "squaredNormPartials", "wallMomentPartials", "fieldNormals", "scaleField"}},
        {with({modes}), {"solveStokesModes", "forcingModes", "solvePressureModes"}},
        {with({forcing}), {"stochasticStressForcing"}},
        {with(couplingSources), {"slotVectorMax", "spreadSlotVector", "takeSpread", "interpolateSlots"}},
        {with(particleSources),
         {"kickToMidpoint", "driftToEnd", "locateAtPositions", "locateDriftPair", "addDriftDifference", "moveWithVelocities", "drawVelocities",
          "interpolateProbe"}},
        {with(exchangeSources),
         {"exchangeRightHandSide", "addEquilibriumSlipSample", "spreadRightHandSide", "startSolve", "combineDirection", "exchangeProduct", "exchangeAdvance",
          "applyImpulse", "slipResponse"}},
    };
}

constexpr int BudgetHistory = 4;
constexpr int FirstBudget = 16;

} // namespace

/**
 * A kernel and its arguments: added at its first launch, set by position at later ones (OpenMM's ComputeKernel needs
 * them added before they are set). Every argument has the device type its kernel declares (int, unsigned int,
 * double): some drivers do not check sizes.
 */
struct ComputeStepBackend::Kernel {
    OpenMM::ComputeKernel kernel;
    bool added = false;
    int next = 0;

    Kernel& begin() {
        next = 0;
        return *this;
    }
    Kernel& arg(ArrayInterface& a) {
        if (added)
            kernel->setArg(next, a);
        else
            kernel->addArg(a);
        next++;
        return *this;
    }
    template <class T>
    Kernel& value(T x) {
        static_assert(std::is_same<T, int>::value || std::is_same<T, unsigned int>::value || std::is_same<T, double>::value, "a device scalar type");
        if (added)
            kernel->setArg(next, x);
        else
            kernel->addArg(x);
        next++;
        return *this;
    }
    void run(int threads, int block) {
        added = true;
        kernel->execute(threads, block);
    }
};

ComputeStepBackend::ComputeStepBackend(OpenMM::ComputeContext& context, const DeviceXYTransformsFactory& makeTransforms, const ChannelParameters& parameters,
                                       const CoupledParticles& particles)
    : cc_(context), params_(parameters), grid_(parameters.grid), particles_(particles), numAtoms_(context.getNumAtoms()),
      paddedAtoms_(context.getPaddedNumAtoms()), compiledKernel_(parameters.kernel) {
    OpenMM::ContextSelector selector(cc_);
    const ChannelGrid& g = grid_;
    transforms_ = makeTransforms(cc_, g);
    block_ = 128;
    while (block_ > cc_.getMaxThreadBlockSize())
        block_ /= 2;
    numPartials_ = std::max(1, std::min((paddedAtoms_ + block_ - 1) / block_, cc_.getNumThreadBlocks()));

    const int faces = (int) g.numFaces(), cells = (int) g.numCells(), modes = (int) g.numModes();
    for (ComputeArray& f : fluid_) {
        f.initialize<double>(cc_, faces, "selmFluid");
        cc_.clearBuffer(f);
    }
    faceSpectrum_.initialize<mm_double2>(cc_, (3 * g.nz - 1) * modes, "selmFaceSpectrum");
    pressure_.initialize<double>(cc_, cells, "selmPressure");
    pressureSpectrum_.initialize<mm_double2>(cc_, g.nz * modes, "selmPressureSpectrum");

    // The particles by atom: inverse masses (0: fixed) and ranks among the coupled ones (the random streams' index).
    std::vector<double> inverseMass(numAtoms_, 0.0);
    std::vector<int> rank(numAtoms_, 0);
    for (std::size_t p = 0; p < particles.size(); p++) {
        inverseMass[particles.index[p]] = particles.inverseMass[p];
        rank[particles.index[p]] = (int) p;
    }
    inverseMass_.initialize<double>(cc_, std::max(1, numAtoms_), "selmInverseMass");
    coupledRank_.initialize<int>(cc_, std::max(1, numAtoms_), "selmCoupledRank");
    dragScale_.initialize<double>(cc_, std::max(1, numAtoms_), "selmDragScale");
    inverseDrag_.initialize<double>(cc_, std::max(1, numAtoms_), "selmInverseDrag");
    if (numAtoms_ > 0) {
        inverseMass_.upload(inverseMass);
        coupledRank_.upload(rank);
    }
    for (ComputeArray& a : averaged_) {
        a.initialize<double>(cc_, std::max(3, 3 * numAtoms_), "selmStepAveragedVelocities");
        cc_.clearBuffer(a);
    }
    atomValues_.initialize<double>(cc_, std::max(3, 3 * numAtoms_), "selmAtomValues");
    probeVelocities_.initialize<double>(cc_, std::max(3, 3 * numAtoms_), "selmProbeVelocities");
    savedPosq_.initialize(cc_, paddedAtoms_, cc_.getPosq().getElementSize(), "selmSavedPosq");
    savedCorrection_.initialize(cc_, paddedAtoms_, cc_.getPosq().getElementSize(), "selmSavedPosqCorrection");
    savedVelm_.initialize(cc_, paddedAtoms_, cc_.getVelm().getElementSize(), "selmSavedVelm");
    for (ComputeArray* a : {&savedPosq_, &savedCorrection_, &savedVelm_})
        cc_.clearBuffer(*a);  // the padding the first pass does not save is restored as OpenMM keeps it: zero
    for (ComputeArray* a : {&kicked_, &located_, &startForces_, &driftDirection_, &steadyVelocities_, &slotValues_, &slotResults_, &rhs_, &diagonal_,
                            &residual_, &precond_, &direction_, &solution_, &product_}) {
        a->initialize<double>(cc_, 3 * paddedAtoms_, "selmSlotVector");
        cc_.clearBuffer(*a);
    }
    accumulator_.initialize(cc_, faces, sizeof(long long), "selmSpreadAccumulator");
    cc_.clearBuffer(accumulator_);
    for (ComputeArray& f : directionShare_) {
        f.initialize<double>(cc_, faces, "selmDirectionShare");
        cc_.clearBuffer(f);
    }
    shareFaces_.initialize<double>(cc_, faces, "selmImpulseShareFaces");
    sharePressure_.initialize<double>(cc_, cells, "selmImpulseSharePressure");
    spreadScales_.initialize<double>(cc_, 1, "selmSpreadScale");
    rhsPartials_.initialize<double>(cc_, 2 * numPartials_, "selmRightHandSidePartials");
    advancePartials_.initialize<double>(cc_, 3 * numPartials_, "selmAdvancePartials");
    productPartials_.initialize<double>(cc_, 2 * numPartials_, "selmProductPartials");
    maxPartials_.initialize<double>(cc_, numPartials_, "selmMaxPartials");
    normPartials_.initialize<double>(cc_, std::max(1, cc_.getNumThreadBlocks()), "selmNormPartials");
    solveState_.initialize<int>(cc_, 2, "selmSolveState");
    cc_.clearBuffer(solveState_);
    solveNorms_.initialize<double>(cc_, 2, "selmSolveNorms");
    scalars_.initialize<double>(cc_, 5 * (ImpulseSolver::MaxIterations + 2), "selmSolveScalars");
    cc_.clearBuffer(scalars_);
    momentGroups_ = normPartials_.getSize();
    flowColumn_.initialize<double>(cc_, 2 * g.nz, "selmFlowColumn");
    cc_.clearBuffer(flowColumn_);
    for (ComputeArray& m : wallMoments_) {
        m.initialize<double>(cc_, 4 * (momentGroups_ + 2), "selmWallMoments");
        cc_.clearBuffer(m);
    }
    report_.initialize<int>(cc_, NumFlags, "selmStepReport");
    cc_.clearBuffer(report_);
    reportHost_.assign(NumFlags, 0);
    reportZeros_.assign(NumFlags, 0);

    // Tables that depend on the grid alone.
    std::vector<double> edges(129), ratios(128);
    RandomStream::zigguratLayers(edges.data(), ratios.data());
    zigguratEdges_.initialize<double>(cc_, 129, "selmZigguratEdges");
    zigguratRatios_.initialize<double>(cc_, 128, "selmZigguratRatios");
    zigguratEdges_.upload(edges);
    zigguratRatios_.upload(ratios);
    std::vector<int> layout;
    std::vector<double> amplitude, synthesis;
    for (int c = 0; c < 3; c++) {
        for (const SpectralThermalForcing::ModeNormals& m : SpectralThermalForcing::normalLayout(g, c)) {
            layout.push_back(m.source);
            layout.push_back(m.first);
            layout.push_back((int) m.kind);
        }
        const GridArray a = SpectralThermalForcing::amplitudes(g, c);
        amplitude.insert(amplitude.end(), a.begin(), a.end());
    }
    for (int c : {0, 2}) {
        const std::vector<double> s = ChannelTransforms::sineSynthesisMatrix(g, c);
        synthesis.insert(synthesis.end(), s.begin(), s.end());
    }
    forcingLayout_.initialize<int>(cc_, (int) layout.size(), "selmForcingLayout");
    forcingLayout_.upload(layout);
    forcingAmplitude_.initialize<double>(cc_, (int) amplitude.size(), "selmForcingAmplitude");
    forcingAmplitude_.upload(amplitude);
    synthesis_.initialize<double>(cc_, (int) synthesis.size(), "selmSineSynthesis");
    synthesis_.upload(synthesis);
    std::vector<double> pressureRows;
    for (const BandedLDLT& f : PressureProjection::modeFactors(g))
        pressureRows.insert(pressureRows.end(), f.rows().begin(), f.rows().end());
    pressureFactors_.initialize<double>(cc_, (int) pressureRows.size(), "selmPressureFactors");
    pressureFactors_.upload(pressureRows);
    compilePrograms(compiledKernel_);
}

ComputeStepBackend::~ComputeStepBackend() = default;

void ComputeStepBackend::compilePrograms(PeskinKernel::Type kernelType) {
    const ChannelGrid& g = grid_;
    const int width = PeskinKernel(kernelType).width();
    std::map<std::string, std::string> defines = {
        {"SELM_DEVICE_CODE", "1"},
        {"NX", std::to_string(g.nx)},
        {"NY", std::to_string(g.ny)},
        {"NZ", std::to_string(g.nz)},
        {"NYH", std::to_string(g.nyHalf())},
        {"INV_H", exact(1.0 / g.h)},
        {"CELL_VOLUME", exact(g.cellVolume())},
        {"INV_VOLUME", exact(1.0 / g.cellVolume())},
        {"CHANNEL_HEIGHT", exact(g.lengthZ())},
        {"CELLS", std::to_string(g.numCells())},
        {"FACES", std::to_string(g.numFaces())},
        {"NUM_ATOMS", std::to_string(numAtoms_)},
        {"PADDED_ATOMS", std::to_string(paddedAtoms_)},
        {"NUM_COUPLED", std::to_string(std::max<std::size_t>(1, particles_.size()))},
        {"WIDTH", std::to_string(width)},
        {"KERNEL_TYPE", std::to_string((int) kernelType)},
        {"BLOCK", std::to_string(block_)},
        {"NUM_PARTIALS", std::to_string(numPartials_)},
        {"MOMENT_GROUPS", std::to_string(momentGroups_)},
        {"STREAM_FLUID_FORCING", std::to_string((unsigned) StepNoise::FluidForcing) + "u"},
        {"STREAM_PARTICLE_IMPULSE", std::to_string((unsigned) StepNoise::ParticleImpulse) + "u"},
        {"STREAM_SLIP_PARTICLE", std::to_string((unsigned) StepNoise::SlipParticle) + "u"},
        {"STREAM_DRIFT_DIRECTION", std::to_string((unsigned) StepNoise::DriftDirection) + "u"},
        {"STREAM_INITIAL_VELOCITIES", std::to_string((unsigned) StepNoise::InitialVelocities) + "u"},
        {"FLAG_OUTSIDE_AT_START", std::to_string(OutsideAtStart)},
        {"FLAG_OUTSIDE_AT_MIDPOINT", std::to_string(OutsideAtMidpoint)},
        {"FLAG_OUTSIDE_AT_END", std::to_string(OutsideAtEnd)},
        {"FLAG_NOT_FINITE_AT_START", std::to_string(NotFiniteAtStart)},
        {"FLAG_NOT_FINITE_AT_END", std::to_string(NotFiniteAtEnd)},
        {"FLAG_FLUID_NOT_FINITE", std::to_string(FluidNotFinite)},
        {"FLAG_FORCE_SATURATED", std::to_string(ForceSaturated)},
        {"FLAG_IMPULSE_BEYOND_RANGE", std::to_string(ImpulseBeyondRange)},
        {"IMPULSE_LIMIT", exact(StateChecks::spreadLimit(particles_.size()))},
    };
    // Compiled aside and swapped in whole: a kernel change that fails to compile leaves the backend as it was.
    std::map<std::string, std::unique_ptr<Kernel>> compiled;
    for (const Program& p : programs()) {
        std::string source;
        for (const char* s : p.sources)
            source += std::string(s) + "\n";
        OpenMM::ComputeProgram program = cc_.compileProgram(source, defines);
        for (const char* name : p.kernels) {
            auto k = std::make_unique<Kernel>();
            k->kernel = program->createKernel(name);
            compiled[name] = std::move(k);
        }
    }
    for (Stencils* s : {&stencils_, &plus_, &minus_}) {
        if (!s->index.isInitialized()) {
            s->index.initialize<int>(cc_, paddedAtoms_ * 6 * width, "selmStencilIndex");
            s->weight.initialize<double>(cc_, paddedAtoms_ * 6 * width, "selmStencilWeight");
            s->count.initialize<int>(cc_, paddedAtoms_ * 6, "selmStencilCount");
            s->squares.initialize<double>(cc_, paddedAtoms_ * 3, "selmStencilSquaredWeights");
        } else if (s->index.getSize() != paddedAtoms_ * 6 * width) {
            s->index.resize(paddedAtoms_ * 6 * width);
            s->weight.resize(paddedAtoms_ * 6 * width);
        }
        for (ComputeArray* a : {&s->index, &s->weight, &s->count, &s->squares})
            cc_.clearBuffer(*a);
    }
    kernels_ = std::move(compiled);
    compiledKernel_ = kernelType;
}

ComputeStepBackend::Kernel& ComputeStepBackend::kernel(const std::string& name) { return *kernels_.at(name); }

void ComputeStepBackend::configure(const ChannelParameters& p) {
    OpenMM::ContextSelector selector(cc_);
    if (p.kernel != compiledKernel_)
        compilePrograms(p.kernel);
    params_ = p;
    momentsStale_ = {{true, true}};
    uploadFactors();
    uploadDrags();
}

void ComputeStepBackend::uploadDrags() {
    const ParticleDrags drags(params_, particles_);
    std::vector<double> scale(std::max(1, numAtoms_), 1.0), inverse(std::max(1, numAtoms_), 0.0);
    for (std::size_t p = 0; p < particles_.size(); p++) {
        scale[particles_.index[p]] = drags.scale[p];
        inverse[particles_.index[p]] = drags.inverse[p];
    }
    if (scale != dragScaleHost_) {
        dragScale_.upload(scale);
        dragScaleHost_ = scale;
    }
    if (inverse != inverseDragHost_) {
        inverseDrag_.upload(inverse);
        inverseDragHost_ = inverse;
    }
}

void ComputeStepBackend::setFlow(const ChannelParameters& p) {
    OpenMM::ContextSelector selector(cc_);
    params_.flow = p.flow;
    flowActive_ = !p.flow.atRest();
    if (flowActive_)
        flowColumn_.upload(p.flow.forcingColumn(grid_, p.fluidViscosity));
}

void ComputeStepBackend::recordWallMoments(FieldRole f, double scale) {
    kernel("wallMomentPartials").begin().arg(fieldRead(f)).value(scale * grid_.h / (double) grid_.numColumns()).arg(stepMoments()).run(momentGroups_ * block_, block_);
}

WallMoments ComputeStepBackend::wallMoments() {
    OpenMM::ContextSelector selector(cc_);
    std::vector<double> slots;
    wallMoments_[momentsCommitted_].download(slots);
    WallMoments sum;
    for (int s = 0; s < momentGroups_ + 2; s++) {
        WallMoments m;
        m.lower = {{slots[4 * s], slots[4 * s + 1]}};
        m.upper = {{slots[4 * s + 2], slots[4 * s + 3]}};
        sum += m;
    }
    return sum;
}

void ComputeStepBackend::uploadFactors() {
    auto upload = [&](ModeFactors& f, double alpha, double beta) {
        if (f.alpha == alpha && f.beta == beta)
            return;
        ModeStokesSolver solver(grid_);
        solver.configure(alpha, beta);
        std::vector<double> kappa2, horizontal, vertical;
        std::vector<mm_double2> a, b;
        for (const ModeStokesSolver::Mode& m : solver.modes()) {
            kappa2.push_back(m.kappa2);
            a.push_back(mm_double2(m.a.real(), m.a.imag()));
            b.push_back(mm_double2(m.b.real(), m.b.imag()));
            horizontal.insert(horizontal.end(), m.horizontal.rows().begin(), m.horizontal.rows().end());
            if (m.kappa2 > 0.0)
                vertical.insert(vertical.end(), m.vertical.rows().begin(), m.vertical.rows().end());
            else
                vertical.resize(vertical.size() + (std::size_t) (grid_.nz - 1) * 3, 0.0);
        }
        if (vertical.empty())
            vertical.push_back(0.0);
        if (!f.kappa2.isInitialized()) {
            f.kappa2.initialize<double>(cc_, (int) kappa2.size(), "selmModeKappa2");
            f.symbolA.initialize<mm_double2>(cc_, (int) a.size(), "selmModeSymbolA");
            f.symbolB.initialize<mm_double2>(cc_, (int) b.size(), "selmModeSymbolB");
            f.horizontal.initialize<double>(cc_, (int) horizontal.size(), "selmModeHorizontalFactors");
            f.vertical.initialize<double>(cc_, (int) vertical.size(), "selmModeVerticalFactors");
        }
        f.kappa2.upload(kappa2);
        f.symbolA.upload(a);
        f.symbolB.upload(b);
        f.horizontal.upload(horizontal);
        f.vertical.upload(vertical);
        f.alpha = alpha;
        f.beta = beta;
    };
    upload(steady_, 0.0, params_.fluidViscosity);
    if (params_.fluidScheme == FluidSchemeType::CrankNicolsonStokes)
        upload(crankNicolson_, params_.fluidDensity / params_.timeStep, 0.5 * params_.fluidViscosity);
}

ComputeArray& ComputeStepBackend::field(FieldRole role) {
    if (role == FieldRole::Fluid)
        return fluid_[committed_];
    ComputeArray* f = &fields_[role];
    if (role == FieldRole::QuasiSteadyFlow) {
        // A step writes the whole flow before it reads it, into the buffer that endStep makes the one shown.
        if (inStep_)
            quasiWritten_ = true;
        f = &quasiSteady_[inStep_ ? 1 - quasiCommitted_ : quasiCommitted_];
    }
    if (!f->isInitialized()) {
        f->initialize<double>(cc_, (int) grid_.numFaces(), "selmField");
        cc_.clearBuffer(*f);
    }
    return *f;
}

ComputeArray& ComputeStepBackend::fluidRead() { return fluid_[fluidWritten_ ? 1 - committed_ : committed_]; }

ComputeArray& ComputeStepBackend::fluidWrite() {
    if (!inStep_)
        return fluid_[committed_];  // between steps the fluid is changed in place (setFluidVelocity's projection)
    fluidWritten_ = true;
    return fluid_[1 - committed_];
}

void ComputeStepBackend::randomArgs(Kernel& k, std::uint64_t step) {
    k.value((unsigned int) step).value((unsigned int) (step >> 32)).value((unsigned int) seed_).value((unsigned int) (seed_ >> 32));
    k.arg(zigguratEdges_).arg(zigguratRatios_);
}

// ---- state ----------------------------------------------------------------------------------------------------

void ComputeStepBackend::hostFromPlanes(ComputeArray& in, FaceField& f) {
    const ChannelGrid& g = grid_;
    std::vector<double> planes;
    in.download(planes);
    f.resize(g);
    std::size_t offset = 0;
    for (int c = 0; c < 3; c++) {
        const int len = g.columnLength(c);
        for (int i = 0; i < g.nx; i++)
            for (int j = 0; j < g.ny; j++)
                for (int k = 0; k < len; k++)
                    f[c][g.index(c, i, j, k)] = planes[offset + ((std::size_t) k * g.nx + i) * g.ny + j];
        offset += g.numComponent(c);
    }
}

void ComputeStepBackend::setPlanesFromHost(const FaceField& f, ComputeArray& out) {
    const ChannelGrid& g = grid_;
    std::vector<double> planes(g.numFaces());
    std::size_t offset = 0;
    for (int c = 0; c < 3; c++) {
        const int len = g.columnLength(c);
        for (int i = 0; i < g.nx; i++)
            for (int j = 0; j < g.ny; j++)
                for (int k = 0; k < len; k++)
                    planes[offset + ((std::size_t) k * g.nx + i) * g.ny + j] = f[c][g.index(c, i, j, k)];
        offset += g.numComponent(c);
    }
    out.upload(planes);
}

void ComputeStepBackend::readField(FieldRole role, FaceField& out) {
    OpenMM::ContextSelector selector(cc_);
    hostFromPlanes(field(role), out);
}

void ComputeStepBackend::writeFluid(const FaceField& u) {
    OpenMM::ContextSelector selector(cc_);
    setPlanesFromHost(u, fluid_[committed_]);
}

double ComputeStepBackend::squaredNorm(FieldRole role) {
    OpenMM::ContextSelector selector(cc_);
    const int groups = normPartials_.getSize();
    kernel("squaredNormPartials").begin().arg(field(role)).arg(normPartials_).run(groups * block_, block_);
    std::vector<double> partials;
    normPartials_.download(partials);
    double sum = 0.0;
    for (double x : partials)
        sum += x;
    return sum;
}

void ComputeStepBackend::drawEquilibriumFluid(std::uint64_t step, double amplitude) {
    OpenMM::ContextSelector selector(cc_);
    ComputeArray& u = fluid_[committed_];
    if (amplitude == 0.0) {
        cc_.clearBuffer(u);
        return;
    }
    Kernel& k = kernel("fieldNormals").begin().value((unsigned int) StepNoise::InitialFluid);
    randomArgs(k, step);
    k.value(1.0).arg(u).run((int) grid_.numFaces(), block_);
    projectInto(u, u);
    kernel("scaleField").begin().arg(u).value(amplitude).run((int) grid_.numFaces(), block_);
}

// ---- particles ------------------------------------------------------------------------------------------------

double ComputeStepBackend::particleKineticEnergy() {
    OpenMM::ContextSelector selector(cc_);
    std::vector<Vec3> v(numAtoms_);
    if (cc_.getUseDoublePrecision() || cc_.getUseMixedPrecision()) {
        std::vector<mm_double4> velm;
        cc_.getVelm().download(velm);
        for (int s = 0; s < numAtoms_; s++)
            v[cc_.getAtomIndex()[s]] = Vec3(velm[s].x, velm[s].y, velm[s].z);
    } else {
        std::vector<mm_float4> velm;
        cc_.getVelm().download(velm);
        for (int s = 0; s < numAtoms_; s++)
            v[cc_.getAtomIndex()[s]] = Vec3(velm[s].x, velm[s].y, velm[s].z);
    }
    return particles_.kineticEnergy(v);
}

void ComputeStepBackend::stepAveragedVelocities(std::vector<Vec3>& out) {
    OpenMM::ContextSelector selector(cc_);
    std::vector<double> a;
    averaged_[averagedCommitted_].download(a);
    out.resize(numAtoms_);
    for (int i = 0; i < numAtoms_; i++)
        out[i] = Vec3(a[3 * i], a[3 * i + 1], a[3 * i + 2]);
}

void ComputeStepBackend::drawEquilibriumVelocities(std::uint64_t step, double kT) {
    OpenMM::ContextSelector selector(cc_);
    Kernel& k = kernel("drawVelocities").begin().arg(cc_.getVelm()).arg(cc_.getAtomIndexArray()).arg(inverseMass_).arg(coupledRank_).value(kT);
    randomArgs(k, step);
    k.run(std::max(1, numAtoms_), block_);
}

// ---- a step's frame -------------------------------------------------------------------------------------------

void ComputeStepBackend::beginStep(std::uint64_t step) {
    OpenMM::ContextSelector selector(cc_);
    if (momentsStale_[1 - momentsCommitted_]) {
        cc_.clearBuffer(stepMoments());
        momentsStale_[1 - momentsCommitted_] = false;
    }
    step_ = step;
    inStep_ = true;
    fluidWritten_ = false;
    quasiWritten_ = false;
    solving_ = false;
    solved_ = false;
}

void ComputeStepBackend::readReport() {
    // The solve's outcome without waiting, then the report with a wait: in order, so both have arrived.
    solveState_.download(solveStateHost_.data(), false);
    solveNorms_.download(solveNormsHost_.data(), false);
    report_.download(reportHost_.data(), true);
    synchronisations_++;
}

StepEnd ComputeStepBackend::endStep(std::uint64_t step, FieldRole fluid) {
    OpenMM::ContextSelector selector(cc_);
    readReport();
    bool failed = false;
    for (int f = 0; f < NumFlags; f++)
        failed = failed || reportHost_[f] != 0;
    if (solving_ && !failed) {
        const int status = solveStateHost_[0];
        if (status == SELM_CG_RUNNING) {
            // The solve's budget ran out first: the step's rest is done again after more iterations.
            fluidWritten_ = false;
            return StepEnd::ExchangeUnfinished;
        }
        if (status != SELM_CG_CONVERGED)
            failed = true;
        else {
            lastIterations_ = solveStateHost_[1];
            recentIterations_.push_back(lastIterations_);
            if ((int) recentIterations_.size() > BudgetHistory)
                recentIterations_.pop_front();
        }
    }
    if (failed)
        refuse(step);
    if (fluidWritten_)
        committed_ = 1 - committed_;
    if (quasiWritten_)
        quasiCommitted_ = 1 - quasiCommitted_;
    averagedCommitted_ = 1 - averagedCommitted_;
    momentsCommitted_ = 1 - momentsCommitted_;
    fluidWritten_ = false;
    solving_ = false;
    inStep_ = false;
    startSaved_ = false;
    return StepEnd::Done;
}

void ComputeStepBackend::abandonStep() {
    // refuse() has restored the start already; a check of the core's that threw between passes has not.
    if (startSaved_)
        restoreStart();
    if (inStep_)
        report_.upload(reportZeros_.data(), true);
    if (solving_)
        cc_.clearBuffer(accumulator_);  // as in refuse()
    fluidWritten_ = false;
    quasiWritten_ = false;
    solving_ = false;
    inStep_ = false;
}

void ComputeStepBackend::restoreStart() {
    savedPosq_.copyTo(cc_.getPosq());
    if (cc_.getUseMixedPrecision())
        savedCorrection_.copyTo(cc_.getPosqCorrection());
    savedVelm_.copyTo(cc_.getVelm());
    startSaved_ = false;
}

void ComputeStepBackend::refuse(std::uint64_t step) {
    // What the device counted, said as the core's checks say it, in the order the host backend checks: the
    // start (finite, forces), each particle at the start and the midpoint, the exchange's solve, the end.
    const std::vector<int>& order = cc_.getAtomIndex();
    auto positions = [&](ArrayInterface& posq, ArrayInterface& correction) {
        std::vector<Vec3> r(numAtoms_);
        if (cc_.getUseDoublePrecision()) {
            std::vector<mm_double4> q;
            posq.download(q);
            for (int s = 0; s < numAtoms_; s++)
                r[order[s]] = Vec3(q[s].x, q[s].y, q[s].z);
        } else {
            std::vector<mm_float4> q, c;
            posq.download(q);
            if (cc_.getUseMixedPrecision())
                correction.download(c);
            for (int s = 0; s < numAtoms_; s++) {
                r[order[s]] = Vec3(q[s].x, q[s].y, q[s].z);
                if (cc_.getUseMixedPrecision())
                    r[order[s]] += Vec3(c[s].x, c[s].y, c[s].z);
            }
        }
        return r;
    };
    auto velocities = [&](ArrayInterface& velm) {
        std::vector<Vec3> v(numAtoms_);
        if (cc_.getUseDoublePrecision() || cc_.getUseMixedPrecision()) {
            std::vector<mm_double4> q;
            velm.download(q);
            for (int s = 0; s < numAtoms_; s++)
                v[order[s]] = Vec3(q[s].x, q[s].y, q[s].z);
        } else {
            std::vector<mm_float4> q;
            velm.download(q);
            for (int s = 0; s < numAtoms_; s++)
                v[order[s]] = Vec3(q[s].x, q[s].y, q[s].z);
        }
        return v;
    };
    auto bySlot = [&](ComputeArray& a) {
        std::vector<double> x;
        a.download(x);
        std::vector<Vec3> v(numAtoms_);
        for (int s = 0; s < numAtoms_; s++)
            v[order[s]] = Vec3(x[3 * s], x[3 * s + 1], x[3 * s + 2]);
        return v;
    };
    const std::vector<Vec3> start = positions(savedPosq_, savedCorrection_), startVelocities = velocities(savedVelm_);
    const std::vector<Vec3> end = positions(cc_.getPosq(), cc_.getPosqCorrection()), endVelocities = velocities(cc_.getVelm()), located = bySlot(located_);
    std::vector<long long> force;
    cc_.getLongForceBuffer().download(force);
    const std::vector<int> flags = reportHost_;
    const bool wasSolving = solving_;
    const ConjugateGradientResult result{(ConjugateGradientResult::Status) solveStateHost_[0], solveStateHost_[1], solveNormsHost_[0], solveNormsHost_[1]};
    FaceField fluid;
    if (flags[FluidNotFinite])
        hostFromPlanes(fluidRead(), fluid);
    restoreStart();
    report_.upload(reportZeros_.data(), true);
    if (wasSolving)
        cc_.clearBuffer(accumulator_);  // a solve cut short leaves its last spreading there; the next one adds to zero
    fluidWritten_ = false;
    solving_ = false;
    inStep_ = false;

    if (flags[NotFiniteAtStart])
        StateChecks::particlesFinite(particles_, start, startVelocities, step);
    if (flags[ForceSaturated]) {
        std::vector<int> slotOf(numAtoms_);
        for (int s = 0; s < numAtoms_; s++)
            slotOf[order[s]] = s;
        // The coupled particles in the host's order: a fixed particle's force is never used, so never refused.
        for (std::size_t p = 0; p < particles_.size(); p++)
            for (int c = 0; c < 3; c++) {
                const int i = particles_.index[p];
                const long long f = force[slotOf[i] + c * paddedAtoms_];
                if (f == (long long) 0x7FFFFFFFFFFFFFFF || f == (long long) 0x8000000000000000) {
                    std::ostringstream m;
                    m << "at step " << step << " the force on particle " << i << " is not finite or beyond the range of OpenMM's fixed-point forces: its "
                      << "xyz"[c] << " component reads " << (double) f / 4294967296.0
                      << " kJ/mol/nm, the end of the range (2^31 kJ/mol/nm), where a NaN lands too. Check the System's forces (an expression evaluated "
                         "outside its domain, a singular potential).";
                    throw Error(m.str());
                }
            }
    }
    for (std::size_t p = 0; p < particles_.size(); p++) {
        const int i = particles_.index[p];
        StateChecks::insideChannel(grid_, i, start[i], describe(StepPoint::Start), step);
        StateChecks::insideChannel(grid_, i, located[i], describe(StepPoint::Midpoint), step);
    }
    if (flags[ImpulseBeyondRange]) {
        const std::vector<Vec3> rhs = bySlot(rhs_), kicked = bySlot(kicked_);
        std::vector<Vec3> forces(numAtoms_), rhsCoupled(particles_.size()), kickedCoupled(particles_.size());
        for (int s = 0; s < numAtoms_; s++)
            for (int c = 0; c < 3; c++)
                forces[order[s]][c] = (double) force[s + c * paddedAtoms_] / 4294967296.0;
        for (std::size_t p = 0; p < particles_.size(); p++) {
            rhsCoupled[p] = rhs[particles_.index[p]];
            kickedCoupled[p] = kicked[particles_.index[p]];
        }
        StateChecks::impulsesInRange(particles_, rhsCoupled, forces, kickedCoupled, step);
    }
    // A solve cut short by the refusal (still running) has no outcome to report.
    if (wasSolving && solveStateHost_[0] != SELM_CG_RUNNING && result.status != ConjugateGradientResult::Status::Converged)
        throw Error(conjugateGradientFailure(result, solveTolerance_));
    StateChecks::particlesFinite(particles_, end, endVelocities, step);
    if (flags[FluidNotFinite])
        StateChecks::fluidFinite(fluid, step);
    for (std::size_t p = 0; p < particles_.size(); p++) {
        const int i = particles_.index[p];
        StateChecks::insideChannel(grid_, i, end[i], describe(StepPoint::End), step);
    }
    throw Error("the step was refused on the device, but no check reproduces it on the host (step " + std::to_string(step) + ")");
}

void ComputeStepBackend::checkReport(std::uint64_t step, StepPoint point) {
    readReport();
    if (reportHost_[OutsideWhenLocated] == 0)
        return;
    report_.upload(reportZeros_.data(), true);
    std::vector<double> x;
    located_.download(x);
    const std::vector<int>& order = cc_.getAtomIndex();
    std::vector<Vec3> r(numAtoms_);
    for (int s = 0; s < numAtoms_; s++)
        r[order[s]] = Vec3(x[3 * s], x[3 * s + 1], x[3 * s + 2]);
    for (std::size_t p = 0; p < particles_.size(); p++)
        StateChecks::insideChannel(grid_, particles_.index[p], r[particles_.index[p]], describe(point), step);
}

// ---- coupling -------------------------------------------------------------------------------------------------

void ComputeStepBackend::locate(bool keepForces, Flag flag) {
    ArrayInterface& correction = cc_.getUseMixedPrecision() ? cc_.getPosqCorrection() : cc_.getPosq();
    kernel("locateAtPositions")
        .begin()
        .arg(cc_.getPosq())
        .arg(correction)
        .arg(cc_.getVelm())
        .arg(cc_.getLongForceBuffer())
        .value(keepForces ? 1 : 0)
        .arg(cc_.getAtomIndexArray())
        .arg(inverseMass_)
        .arg(located_)
        .arg(startForces_)
        .arg(stencils_.index)
        .arg(stencils_.weight)
        .arg(stencils_.count)
        .arg(stencils_.squares)
        .arg(report_)
        .value((int) flag)
        .run(paddedAtoms_, block_);
}

void ComputeStepBackend::locateAtPositions(StepPoint point, std::uint64_t step) {
    OpenMM::ContextSelector selector(cc_);
    locate(false, OutsideWhenLocated);
    checkReport(step, point);
}

void ComputeStepBackend::uploadByRank(const std::vector<Vec3>& byRank, ComputeArray& bySlot) {
    const std::vector<int>& order = cc_.getAtomIndex();
    std::vector<int> rank(numAtoms_, -1);
    for (std::size_t p = 0; p < particles_.size(); p++)
        rank[particles_.index[p]] = (int) p;
    std::vector<double> values(3 * paddedAtoms_, 0.0);
    for (int s = 0; s < numAtoms_; s++)
        if (rank[order[s]] >= 0)
            for (int c = 0; c < 3; c++)
                values[3 * s + c] = byRank[rank[order[s]]][c];
    bySlot.upload(values);
}

void ComputeStepBackend::downloadByRank(ComputeArray& bySlot, std::vector<Vec3>& byRank) {
    const std::vector<int>& order = cc_.getAtomIndex();
    std::vector<int> rank(numAtoms_, -1);
    for (std::size_t p = 0; p < particles_.size(); p++)
        rank[particles_.index[p]] = (int) p;
    std::vector<double> values;
    bySlot.download(values);
    byRank.assign(particles_.size(), Vec3());
    for (int s = 0; s < numAtoms_; s++)
        if (rank[order[s]] >= 0)
            byRank[rank[order[s]]] = Vec3(values[3 * s], values[3 * s + 1], values[3 * s + 2]);
}

void ComputeStepBackend::spreadSlots(ComputeArray& values, double factor, Stencils& s, ComputeArray& out, bool add) {
    kernel("slotVectorMax").begin().arg(values).arg(maxPartials_).run(numPartials_ * block_, block_);
    kernel("spreadSlotVector")
        .begin()
        .arg(values)
        .value(factor)
        .arg(maxPartials_)
        .arg(s.index)
        .arg(s.weight)
        .arg(s.count)
        .arg(accumulator_)
        .arg(spreadScales_)
        .value(0)
        .run(numPartials_ * block_, block_);
    kernel("takeSpread").begin().arg(accumulator_).arg(spreadScales_).value(0).value(add ? 1 : 0).arg(out).run((int) grid_.numFaces(), block_);
}

void ComputeStepBackend::solvePressure(bool forTheSolve) {
    transforms_->forward(grid_.nz, pressure_, pressureSpectrum_);
    kernel("solvePressureModes")
        .begin()
        .arg(pressureSpectrum_)
        .arg(pressureFactors_)
        .arg(solveState_)
        .value(forTheSolve ? 1 : 0)
        .arg(accumulator_)
        .value(forTheSolve ? 1 : 0)
        .run((int) std::max(grid_.numModes(), grid_.numFaces()), block_);
    transforms_->inverse(grid_.nz, pressureSpectrum_, pressure_);
}

void ComputeStepBackend::projectInto(ComputeArray& in, ComputeArray& out) {
    kernel("divergence").begin().arg(in).arg(pressure_).run((int) grid_.numCells(), block_);
    solvePressure(false);
    kernel("addGradient").begin().arg(pressure_).arg(in).arg(out).run((int) grid_.numCells(), block_);
}

void ComputeStepBackend::applySlipResponse(const std::vector<Vec3>& q, std::vector<Vec3>& out) {
    OpenMM::ContextSelector selector(cc_);
    uploadByRank(q, slotValues_);
    spreadSlots(slotValues_, 1.0, stencils_, directionShare_[0], false);
    kernel("divergence").begin().arg(directionShare_[0]).arg(pressure_).run((int) grid_.numCells(), block_);
    solvePressure(false);
    kernel("slipResponse")
        .begin()
        .arg(slotValues_)
        .arg(cc_.getAtomIndexArray())
        .arg(inverseMass_)
        .value(1.0 / params_.fluidDensity)
        .arg(directionShare_[0])
        .arg(pressure_)
        .arg(stencils_.index)
        .arg(stencils_.weight)
        .arg(stencils_.count)
        .arg(slotResults_)
        .run(paddedAtoms_, block_);
    downloadByRank(slotResults_, out);
}

double ComputeStepBackend::isolatedParticleSlipEigenvalue(const ChannelParameters& parameters, double inverseMass) {
    if (!hostProjection_) {
        hostTransforms_ = std::make_unique<ChannelTransforms>(grid_);
        hostProjection_ = std::make_unique<PressureProjection>(*hostTransforms_);
    }
    return StabilityLimits::isolatedParticleSlipEigenvalue(parameters, *hostProjection_, inverseMass);
}

// ---- the inertial splitting -----------------------------------------------------------------------------------

void ComputeStepBackend::kickToMidpoint(double dt, std::uint64_t step) {
    OpenMM::ContextSelector selector(cc_);
    ArrayInterface& correction = cc_.getUseMixedPrecision() ? cc_.getPosqCorrection() : cc_.getPosq();
    startSaved_ = true;
    kernel("kickToMidpoint")
        .begin()
        .arg(cc_.getPosq())
        .arg(correction)
        .arg(cc_.getVelm())
        .arg(cc_.getLongForceBuffer())
        .arg(cc_.getAtomIndexArray())
        .arg(inverseMass_)
        .value(dt)
        .arg(kicked_)
        .arg(located_)
        .arg(stepAveraged())
        .arg(savedPosq_)
        .arg(savedCorrection_)
        .arg(savedVelm_)
        .arg(stencils_.index)
        .arg(stencils_.weight)
        .arg(stencils_.count)
        .arg(stencils_.squares)
        .arg(report_)
        .run(paddedAtoms_, block_);
}

void ComputeStepBackend::driftToEnd(double dt) {
    ArrayInterface& correction = cc_.getUseMixedPrecision() ? cc_.getPosqCorrection() : cc_.getPosq();
    kernel("driftToEnd")
        .begin()
        .arg(cc_.getPosq())
        .arg(correction)
        .arg(cc_.getVelm())
        .arg(cc_.getAtomIndexArray())
        .arg(inverseMass_)
        .value(dt)
        .arg(kicked_)
        .arg(located_)
        .arg(stepAveraged())
        .arg(solveState_)
        .value(solving_ ? 1 : 0)
        .arg(fluidRead())
        .arg(report_)
        .run((int) std::max<std::size_t>(paddedAtoms_, grid_.numFaces()), block_);
}

void ComputeStepBackend::exchangeRightHandSide(double x, double amplitude) {
    Kernel& k = kernel("exchangeRightHandSide")
                    .begin()
                    .arg(cc_.getAtomIndexArray())
                    .arg(inverseMass_)
                    .arg(coupledRank_)
                    .arg(dragScale_)
                    .arg(kicked_)
                    .arg(fluidRead())
                    .arg(stencils_.index)
                    .arg(stencils_.weight)
                    .arg(stencils_.count)
                    .value(x)
                    .value(amplitude);
    randomArgs(k, step_);
    k.arg(rhs_).arg(rhsPartials_).arg(report_).run(numPartials_ * block_, block_);
}

void ComputeStepBackend::addEquilibriumSlipSample(double x, double kT, double fluidAmplitude) {
    if (!slipWhite_.isInitialized())
        slipWhite_.initialize<double>(cc_, (int) grid_.numFaces(), "selmSlipWhiteNoise");
    Kernel& normals = kernel("fieldNormals").begin().value((unsigned int) StepNoise::SlipFluid);
    randomArgs(normals, step_);
    normals.value(1.0).arg(slipWhite_).run((int) grid_.numFaces(), block_);
    kernel("divergence").begin().arg(slipWhite_).arg(pressure_).run((int) grid_.numCells(), block_);
    solvePressure(false);
    Kernel& k = kernel("addEquilibriumSlipSample")
                    .begin()
                    .arg(cc_.getAtomIndexArray())
                    .arg(inverseMass_)
                    .arg(coupledRank_)
                    .arg(dragScale_)
                    .arg(slipWhite_)
                    .arg(pressure_)
                    .arg(stencils_.index)
                    .arg(stencils_.weight)
                    .arg(stencils_.count)
                    .value(x)
                    .value(kT)
                    .value(fluidAmplitude);
    randomArgs(k, step_);
    k.arg(rhs_).arg(rhsPartials_).run(numPartials_ * block_, block_);
}

void ComputeStepBackend::takeRightHandSideAsImpulse() {
    kernel("spreadRightHandSide")
        .begin()
        .arg(rhs_)
        .arg(rhsPartials_)
        .arg(cc_.getAtomIndexArray())
        .arg(dragScale_)
        .arg(stencils_.index)
        .arg(stencils_.weight)
        .arg(stencils_.count)
        .arg(accumulator_)
        .arg(scalars_)
        .run(numPartials_ * block_, block_);
    kernel("combineDirection")
        .begin()
        .value(0)
        .value(0.0)
        .value(0)
        .arg(advancePartials_)
        .arg(solveState_)
        .arg(solveNorms_)
        .arg(scalars_)
        .arg(accumulator_)
        .arg(directionShare_[1])
        .arg(directionShare_[0])
        .arg(pressure_)
        .run((int) grid_.numCells(), block_);
    transforms_->forward(grid_.nz, pressure_, pressureSpectrum_);
    kernel("solvePressureModes")
        .begin()
        .arg(pressureSpectrum_)
        .arg(pressureFactors_)
        .arg(solveState_)
        .value(0)
        .arg(accumulator_)
        .value(1)
        .run((int) std::max(grid_.numModes(), grid_.numFaces()), block_);
    transforms_->inverse(grid_.nz, pressureSpectrum_, pressure_);
    solved_ = false;
}

ConjugateGradientResult ComputeStepBackend::solveImpulse(double c, double tolerance, int maxIterations) {
    if (!solving_) {
        solving_ = true;
        solved_ = true;
        nextIteration_ = 1;
        solveTolerance_ = tolerance;
        solveMax_ = maxIterations;
        kernel("startSolve")
            .begin()
            .arg(rhs_)
            .arg(rhsPartials_)
            .arg(cc_.getAtomIndexArray())
            .arg(inverseMass_)
            .arg(dragScale_)
            .arg(stencils_.squares)
            .value(c)
            .value(params_.fluidDensity)
            .arg(stencils_.index)
            .arg(stencils_.weight)
            .arg(stencils_.count)
            .arg(diagonal_)
            .arg(residual_)
            .arg(precond_)
            .arg(direction_)
            .arg(solution_)
            .arg(accumulator_)
            .arg(shareFaces_)
            .arg(sharePressure_)
            .arg(solveState_)
            .arg(solveNorms_)
            .arg(scalars_)
            .arg(advancePartials_)
            .run(numPartials_ * block_, block_);
    }
    // The budget: the most iterations of the recent solves and one more (a continuation: half as many again).
    int budget = FirstBudget;
    if (!recentIterations_.empty())
        budget = *std::max_element(recentIterations_.begin(), recentIterations_.end()) + 1;
    if (nextIteration_ > 1)
        budget = std::max(4, budget / 2);
    budget = std::max(1, std::min(budget, solveMax_ - nextIteration_ + 1));
    const int cells = (int) grid_.numCells(), faces = (int) grid_.numFaces();
    for (int k = nextIteration_; k < nextIteration_ + budget; k++) {
        ComputeArray &current = directionShare_[k & 1], &previous = directionShare_[1 - (k & 1)];
        kernel("combineDirection")
            .begin()
            .value(k)
            .value(tolerance)
            .value(maxIterations)
            .arg(advancePartials_)
            .arg(solveState_)
            .arg(solveNorms_)
            .arg(scalars_)
            .arg(accumulator_)
            .arg(previous)
            .arg(current)
            .arg(pressure_)
            .run(cells, block_);
        transforms_->forward(grid_.nz, pressure_, pressureSpectrum_);
        kernel("solvePressureModes")
            .begin()
            .arg(pressureSpectrum_)
            .arg(pressureFactors_)
            .arg(solveState_)
            .value(1)
            .arg(accumulator_)
            .value(1)
            .run((int) std::max(grid_.numModes(), (std::size_t) faces), block_);
        transforms_->inverse(grid_.nz, pressureSpectrum_, pressure_);
        kernel("exchangeProduct")
            .begin()
            .value(k)
            .arg(solveState_)
            .arg(scalars_)
            .arg(cc_.getAtomIndexArray())
            .arg(inverseMass_)
            .arg(dragScale_)
            .value(c)
            .value(1.0 / params_.fluidDensity)
            .arg(current)
            .arg(pressure_)
            .arg(stencils_.index)
            .arg(stencils_.weight)
            .arg(stencils_.count)
            .arg(precond_)
            .arg(direction_)
            .arg(product_)
            .arg(productPartials_)
            .run(numPartials_ * block_, block_);
        kernel("exchangeAdvance")
            .begin()
            .value(k)
            .arg(solveState_)
            .arg(scalars_)
            .arg(productPartials_)
            .arg(cc_.getAtomIndexArray())
            .arg(dragScale_)
            .arg(direction_)
            .arg(product_)
            .arg(diagonal_)
            .arg(solution_)
            .arg(residual_)
            .arg(precond_)
            .arg(stencils_.index)
            .arg(stencils_.weight)
            .arg(stencils_.count)
            .arg(accumulator_)
            .arg(current)
            .arg(pressure_)
            .arg(shareFaces_)
            .arg(sharePressure_)
            .arg(advancePartials_)
            .run(numPartials_ * block_, block_);
    }
    solveLast_ = nextIteration_ + budget - 1;
    nextIteration_ += budget;
    return {ConjugateGradientResult::Status::Pending, solveLast_, 0.0, 0.0};
}

void ComputeStepBackend::applyImpulse(double inverseDensity) {
    ComputeArray& in = fluidRead();
    ComputeArray& out = fluidWrite();
    const bool solved = solved_;
    kernel("applyImpulse")
        .begin()
        .value(solved ? 1 : 0)
        .value(solveLast_)
        .value(solveTolerance_)
        .value(solveMax_)
        .arg(advancePartials_)
        .arg(solveState_)
        .arg(solveNorms_)
        .arg(solved ? solution_ : rhs_)
        .arg(cc_.getAtomIndexArray())
        .arg(inverseMass_)
        .arg(dragScale_)
        .arg(kicked_)
        .arg(solved ? shareFaces_ : directionShare_[0])
        .arg(solved ? sharePressure_ : pressure_)
        .value(inverseDensity)
        .arg(in)
        .arg(out)
        .arg(accumulator_)
        .run(numPartials_ * block_, block_);
}

// ---- fields and solves ----------------------------------------------------------------------------------------

void ComputeStepBackend::generateThermalForcing(FieldRole out, double scale) {
    if (params_.thermalForcing == ThermalForcingType::StochasticStress) {
        Kernel& k = kernel("stochasticStressForcing").begin().value(scale);
        randomArgs(k, step_);
        k.arg(fieldWrite(out)).run((int) grid_.numFaces(), block_);
        return;
    }
    Kernel& k = kernel("forcingModes").begin().arg(faceSpectrum_).value(scale).arg(forcingLayout_).arg(forcingAmplitude_).arg(synthesis_);
    randomArgs(k, step_);
    k.run((int) grid_.numModes(), block_);
    transforms_->inverse(3 * grid_.nz - 1, faceSpectrum_, fieldWrite(out));
}

void ComputeStepBackend::applyFaceLaplacian(FieldRole in, double b, FieldRole out, double a, double flowScale) {
    ComputeArray& x = fieldRead(in);
    ComputeArray& previous = fieldRead(out);
    ComputeArray& result = fieldWrite(out);
    kernel("applyFaceLaplacian")
        .begin()
        .arg(x)
        .value(b)
        .arg(previous)
        .value(a)
        .value(flowActive_ ? flowScale : 0.0)
        .arg(flowColumn_)
        .arg(result)
        .run((int) grid_.numFaces(), block_);
}

void ComputeStepBackend::addScaled(FieldRole self, double a, FieldRole x) {
    ComputeArray& s = fieldRead(self);
    ComputeArray& y = fieldRead(x);
    ComputeArray& result = fieldWrite(self);
    kernel("addScaled").begin().arg(s).value(a).arg(y).arg(result).run((int) grid_.numFaces(), block_);
}

void ComputeStepBackend::project(FieldRole f) {
    OpenMM::ContextSelector selector(cc_);
    ComputeArray& in = fieldRead(f);
    ComputeArray& out = fieldWrite(f);
    projectInto(in, out);
}

void ComputeStepBackend::toModes(StokesSolve solve, FieldRole f) { transforms_->forward(3 * grid_.nz - 1, fieldRead(f), faceSpectrum_); }

void ComputeStepBackend::solveInModes(StokesSolve solve, const ModeRightHandSide& rhs, FieldRole out) {
    ModeFactors& f = (solve == StokesSolve::Steady ? steady_ : crankNicolson_);
    const double xy = (double) grid_.nx * grid_.ny;
    Kernel& k = kernel("solveStokesModes")
                    .begin()
                    .arg(faceSpectrum_)
                    .arg(f.kappa2)
                    .arg(f.symbolA)
                    .arg(f.symbolB)
                    .arg(f.horizontal)
                    .arg(f.vertical)
                    .value(rhs.helmholtz ? 1 : 0)
                    .value(rhs.a)
                    .value(rhs.b)
                    .value(rhs.forcingScale * xy)
                    .arg(forcingLayout_)
                    .arg(forcingAmplitude_)
                    .arg(synthesis_);
    randomArgs(k, step_);
    const double momentScale = grid_.h / xy;
    k.value(flowActive_ ? rhs.flowScale * xy : 0.0)
        .arg(flowColumn_)
        .value(rhs.momentsBefore * momentScale)
        .value(rhs.momentsAfter * momentScale)
        .arg(stepMoments())
        .value(1.0 / xy)
        .run((int) grid_.numModes(), block_);
    transforms_->inverse(3 * grid_.nz - 1, faceSpectrum_, fieldWrite(out));
}

void ComputeStepBackend::solveStokes(StokesSolve solve, FieldRole in, FieldRole out) {
    OpenMM::ContextSelector selector(cc_);
    toModes(solve, in);
    solveInModes(solve, ModeRightHandSide(), out);
}

// ---- the overdamped step --------------------------------------------------------------------------------------

void ComputeStepBackend::locateAtStart(std::uint64_t step) {
    OpenMM::ContextSelector selector(cc_);
    locate(true, OutsideAtStart);
}

void ComputeStepBackend::spreadForces() { spreadSlots(startForces_, 1.0, stencils_, field(FieldRole::ForceDensity), false); }

void ComputeStepBackend::locateDriftPairAndSpread(std::uint64_t step, double delta, double scale, StepProfile& profile) {
    Kernel& k = kernel("locateDriftPair").begin().arg(cc_.getAtomIndexArray()).arg(inverseMass_).arg(coupledRank_).arg(located_).value(delta);
    randomArgs(k, step);
    k.arg(driftDirection_)
        .arg(plus_.index)
        .arg(plus_.weight)
        .arg(plus_.count)
        .arg(plus_.squares)
        .arg(minus_.index)
        .arg(minus_.weight)
        .arg(minus_.count)
        .arg(minus_.squares)
        .run(paddedAtoms_, block_);
    spreadSlots(driftDirection_, scale, plus_, field(FieldRole::ForceDensity), true);
    spreadSlots(driftDirection_, -scale, minus_, field(FieldRole::ForceDensity), true);
}

void ComputeStepBackend::interpolateQuasiSteadyFlow() {
    ComputeArray& flow = field(FieldRole::QuasiSteadyFlow);
    kernel("interpolateSlots")
        .begin()
        .arg(flow)
        .arg(flow)
        .value(0)
        .arg(stencils_.index)
        .arg(stencils_.weight)
        .arg(stencils_.count)
        .arg(cc_.getAtomIndexArray())
        .arg(inverseMass_)
        .arg(steadyVelocities_)
        .run(paddedAtoms_, block_);
}

void ComputeStepBackend::spreadDriftDirection() { spreadSlots(driftDirection_, 1.0, stencils_, field(FieldRole::DriftFlow), false); }

void ComputeStepBackend::addDriftDifference(double scale) {
    kernel("addDriftDifference")
        .begin()
        .arg(field(FieldRole::DriftFlow))
        .value(scale)
        .arg(cc_.getAtomIndexArray())
        .arg(inverseMass_)
        .arg(plus_.index)
        .arg(plus_.weight)
        .arg(plus_.count)
        .arg(minus_.index)
        .arg(minus_.weight)
        .arg(minus_.count)
        .arg(steadyVelocities_)
        .run(paddedAtoms_, block_);
}

void ComputeStepBackend::moveWithVelocities(double dt) {
    ArrayInterface& correction = cc_.getUseMixedPrecision() ? cc_.getPosqCorrection() : cc_.getPosq();
    startSaved_ = true;
    kernel("moveWithVelocities")
        .begin()
        .arg(cc_.getPosq())
        .arg(correction)
        .arg(cc_.getVelm())
        .arg(cc_.getAtomIndexArray())
        .arg(inverseMass_)
        .value(dt)
        .arg(located_)
        .arg(steadyVelocities_)
        .arg(stepAveraged())
        .arg(savedPosq_)
        .arg(savedCorrection_)
        .arg(savedVelm_)
        .arg(field(FieldRole::QuasiSteadyFlow))
        .arg(report_)
        .run((int) std::max<std::size_t>(paddedAtoms_, grid_.numFaces()), block_);
}

// ---- the steady-velocity probe --------------------------------------------------------------------------------

void ComputeStepBackend::spreadForces(const std::vector<Vec3>& forces) {
    OpenMM::ContextSelector selector(cc_);
    // Only the coupled particles' forces: a fixed particle's would set the spreading's fixed-point scale.
    std::vector<Vec3> coupled(particles_.size());
    for (std::size_t p = 0; p < particles_.size(); p++)
        coupled[p] = forces[particles_.index[p]];
    uploadByRank(coupled, slotValues_);
    spreadSlots(slotValues_, 1.0, stencils_, field(FieldRole::ProbeFlow), false);
}

void ComputeStepBackend::interpolateProbe(const std::vector<Vec3>& forces, double slip, std::vector<Vec3>& out) {
    OpenMM::ContextSelector selector(cc_);
    std::vector<double> byAtom(3 * std::max(1, numAtoms_), 0.0);
    for (int i = 0; i < numAtoms_; i++)
        for (int c = 0; c < 3; c++)
            byAtom[3 * i + c] = forces[i][c];
    atomValues_.upload(byAtom);
    kernel("interpolateProbe")
        .begin()
        .arg(field(FieldRole::ProbeFlow))
        .arg(atomValues_)
        .value(slip)
        .arg(cc_.getAtomIndexArray())
        .arg(inverseMass_)
        .arg(inverseDrag_)
        .arg(stencils_.index)
        .arg(stencils_.weight)
        .arg(stencils_.count)
        .arg(probeVelocities_)
        .run(std::max(1, numAtoms_), block_);
    std::vector<double> v;
    probeVelocities_.download(v);
    out.resize(numAtoms_);
    for (int i = 0; i < numAtoms_; i++)
        out[i] = Vec3(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
}

} // namespace SELM
