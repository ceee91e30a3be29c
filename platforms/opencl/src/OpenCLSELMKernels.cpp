#include "OpenCLSELMKernels.h"
#include "DeviceXYTransforms.h"
#include "ReferenceSELMKernels.h"
#include "internal/ChannelParametersFromIntegrator.h"
#include "selm/ConjugateGradients.h"
#include "selm/DragExchange.h"
#include "selm/LaplacianSymbols.h"
#include "selm/ModeStokesSolver.h"
#include "selm/PressureProjection.h"
#include "selm/RandomStream.h"
#include "selm/SchemeNames.h"
#include "selm/SpectralThermalForcing.h"
#include "selm/StepNoise.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ContextImpl.h"
#include "openmm/internal/OSRngSeed.h"
#include <array>
#include <cmath>
#include <iomanip>
#include <sstream>

using namespace SELM;
using OpenMM::OpenCLArray;
using OpenMM::mm_double2;
using OpenMM::mm_double4;
using OpenMM::mm_int4;
using OpenMM::OpenMMException;
using OpenMM::Vec3;

namespace SELM {
/** The device programs (the .cl files of kernels/, embedded at build time). */
extern const char* openclSELMSource;
} // namespace SELM

namespace {
constexpr int ReductionSize = 256;
enum Flag { OutsideAtStart = 1, OutsideAtMidpoint = 2, OutsideAtEnd = 4, NotFinite = 8, FluidNotFinite = 16 };

struct LocalBytes {
    std::size_t bytes;
};
void setArg(cl::Kernel& k, int i, OpenCLArray& a) { k.setArg<cl::Buffer>(i, a.getDeviceBuffer()); }
void setArg(cl::Kernel& k, int i, double x) { k.setArg<cl_double>(i, x); }
void setArg(cl::Kernel& k, int i, int x) { k.setArg<cl_int>(i, x); }
void setArg(cl::Kernel& k, int i, std::uint32_t x) { k.setArg<cl_uint>(i, x); }
void setArg(cl::Kernel& k, int i, LocalBytes l) { k.setArg(i, l.bytes, nullptr); }
// Every argument with the OpenCL type its kernel declares (PoCL does not check scalar sizes).
template <class... Args>
void setArgs(cl::Kernel& k, Args&&... args) {
    int i = 0;
    (setArg(k, i++, args), ...);
}

std::string exact(double x) {
    std::ostringstream s;
    s << std::scientific << std::setprecision(17) << x;
    return "((double) " + s.str() + ")";
}

// FFTW's RODFT01 (DST-III, n = len) and RODFT00 (DST-I) as matrices: Y_k = sum_j S[k][j] X_j.
std::vector<double> sineSynthesisMatrix(int len, bool dstI) {
    std::vector<double> s((std::size_t) len * len);
    for (int k = 0; k < len; k++)
        for (int j = 0; j < len; j++) {
            if (dstI)
                s[(std::size_t) k * len + j] = 2.0 * std::sin(M_PI * (j + 1) * (k + 1) / (len + 1));
            else
                s[(std::size_t) k * len + j] = (j == len - 1 ? ((k % 2) ? -1.0 : 1.0) : 2.0 * std::sin(M_PI * (j + 1) * (2 * k + 1) / (2.0 * len)));
        }
    return s;
}

/**
 * Where each mode's forcing coefficients come from, in the order SpectralThermalForcing::fillCoefficients consumes
 * the normals (components u, v, w one after the other): (source mode, first normal, kind, 0) with kind 0 one real
 * normal per level, 1 a pair, 2 the conjugate of the source mode's pair.
 */
std::vector<mm_int4> spectralNormalLayout(const ChannelGrid& g) {
    std::vector<mm_int4> layout(3 * g.numModes());
    int next = 0;
    for (int c = 0; c < 3; c++) {
        const int len = g.columnLength(c);
        for (int kx = 0; kx < g.nx; kx++) {
            const int partner = (g.nx - kx) % g.nx;
            for (int ky = 0; ky < g.nyHalf(); ky++) {
                const bool selfConjugatePlane = (ky == 0 || 2 * ky == g.ny);
                if (selfConjugatePlane && partner < kx)
                    continue;
                const int m = kx * g.nyHalf() + ky, mp = partner * g.nyHalf() + ky;
                const bool real = selfConjugatePlane && partner == kx;
                layout[c * g.numModes() + m] = mm_int4(m, next, real ? 0 : 1, 0);
                if (selfConjugatePlane && !real)
                    layout[c * g.numModes() + mp] = mm_int4(m, next, 2, 0);
                next += (real ? 1 : 2) * len;
            }
        }
    }
    return layout;
}

std::string precisionOf(OpenMM::OpenCLContext& cl) {
    return cl.getUseDoublePrecision() ? "double" : cl.getUseMixedPrecision() ? "mixed" : "single";
}
} // namespace

struct OpenCLIntegrateSELMChannelStepKernel::Kernels {
    cl::Kernel fillNormals, locateStencils, interpolate, spreadScale, spreadFixed, takeSpread, divergence, addGradient, scaleComponent,
        addScaledComponent, applyHelmholtz, solveStokesModes, solvePressureModes, addSpectralForcing, kickToMidpoint, exchangeRightHandSide,
        startConjugateGradients, exchangeProduct, conjugateGradientStep, conjugateDirection, sumTerms, applyImpulse, driftToEnd;
};

void OpenCLIntegrateSELMChannelStepKernel::checkSupported(const ChannelParameters& p) {
    std::vector<std::string> lacks;
    if (p.fluidScheme != FluidSchemeType::CrankNicolsonStokes)
        lacks.push_back("fluid scheme '" + fluidSchemes().name(p.fluidScheme) + "'");
    if (p.exchangeScheme != ExchangeSchemeType::Midpoint)
        lacks.push_back("exchange scheme '" + exchangeSchemes().name(p.exchangeScheme) + "'");
    if (p.kernel != PeskinKernel::Type::FourPoint)
        lacks.push_back("kernel '" + kernels().name(p.kernel) + "'");
    if (p.thermalForcing != ThermalForcingType::Spectral)
        lacks.push_back("thermal forcing '" + thermalForcings().name(p.thermalForcing) + "'");
    if (lacks.empty())
        return;
    std::string what;
    for (std::size_t i = 0; i < lacks.size(); i++)
        what += (i == 0 ? "" : i + 1 == lacks.size() ? " and " : ", ") + lacks[i];
    throw OpenMMException("SELMChannelIntegrator: the OpenCL kernel does not support " + what +
                          "; it runs fluid scheme 'crank-nicolson', exchange scheme 'midpoint', kernel 'peskin4' and thermal forcing 'spectral' "
                          "(in every Precision). Use the CPU or Reference platform for the others.");
}

void OpenCLIntegrateSELMChannelStepKernel::checkDevice(const std::string& deviceName, bool doublePrecision, bool longAtomics, const std::string& precision) {
    // The fluid, the exchange and the coupling are double precision in every Precision (docs/opencl.md): the device
    // needs cl_khr_fp64 even where OpenMM's own single-precision kernels would not; the fixed-point spreading needs
    // 64-bit atomics (as OpenMM judges them: some NVIDIA drivers have them without listing the extension).
    std::vector<std::string> missing;
    if (!doublePrecision)
        missing.push_back("cl_khr_fp64");
    if (!longAtomics)
        missing.push_back("cl_khr_int64_base_atomics");
    if (missing.empty())
        return;
    const std::string what = missing[0] + (missing.size() > 1 ? " and " + missing[1] : std::string());
    throw OpenMMException("SELMChannelIntegrator: the OpenCL device '" + deviceName + "' lacks the extension" + (missing.size() > 1 ? "s " : " ") + what +
                          ", which the OpenCL kernel needs in every Precision (asked for: '" + precision +
                          "'): it keeps the fluid, the drag exchange and the coupling in double precision (cl_khr_fp64) and spreads in "
                          "64-bit fixed point (cl_khr_int64_base_atomics). Use a device that has them (OpenCLPlatformIndex, DeviceIndex) "
                          "or the CPU or Reference platform.");
}

OpenCLIntegrateSELMChannelStepKernel::OpenCLIntegrateSELMChannelStepKernel(std::string name, const OpenMM::Platform& platform, OpenMM::OpenCLContext& cl)
    : IntegrateSELMChannelStepKernel(name, platform), cl_(cl) {}

OpenCLIntegrateSELMChannelStepKernel::~OpenCLIntegrateSELMChannelStepKernel() = default;

void OpenCLIntegrateSELMChannelStepKernel::initializeField(DeviceField& f, const std::string& name) {
    const ChannelGrid& g = params_.grid;
    for (int c = 0; c < 3; c++) {
        f.comp[c].initialize<double>(cl_, (int) g.numComponent(c), name + "uvw"[c]);
        cl_.clearBuffer(f.comp[c]);
    }
}

void OpenCLIntegrateSELMChannelStepKernel::initialize(const OpenMM::System& system, const SELMChannelIntegrator& integrator) {
    cl_.initializeContexts();
    if (system.getNumConstraints() > 0)
        throw OpenMMException("SELMChannelIntegrator: the System has " + std::to_string(system.getNumConstraints()) +
                              " constraints; constraints are not supported (use a stiff HarmonicBondForce instead)");
    numAtoms_ = system.getNumParticles();
    masses_.resize(numAtoms_);
    for (int i = 0; i < numAtoms_; i++) {
        if (system.isVirtualSite(i))
            throw OpenMMException("SELMChannelIntegrator: particle " + std::to_string(i) + " is a virtual site; virtual sites are not supported");
        masses_[i] = system.getParticleMass(i);
    }
    params_ = channelParameters(integrator);
    params_.validate();
    checkSupported(params_);
    checkDevice(cl_.getDevice().getInfo<CL_DEVICE_NAME>(), cl_.getSupportsDoublePrecision(), cl_.getSupports64BitGlobalAtomics(), precisionOf(cl_));
    Vec3 box[3];
    system.getDefaultPeriodicBoxVectors(box[0], box[1], box[2]);
    checkBoxMatchesGrid(box, params_.grid);
    const int seed = (integrator.getRandomNumberSeed() == 0 ? osrngseed() : integrator.getRandomNumberSeed());
    seed_ = (std::uint64_t) (std::uint32_t) seed;
    host_ = std::make_unique<ChannelDynamics>(params_, masses_, seed_);
    const ChannelGrid& g = params_.grid;

    // Coupled particles by original index: their rank picks their particle normals (the core's order).
    std::vector<int> rank(numAtoms_, -1);
    for (int i = 0; i < numAtoms_; i++)
        if (masses_[i] > 0.0)
            rank[i] = numCoupled_++;
    coupledRank_.initialize<int>(cl_, std::max(1, numAtoms_), "selmCoupledRank");
    rank.resize(std::max(1, numAtoms_), -1);
    coupledRank_.upload(rank);

    const int slots = cl_.getPaddedNumAtoms();
    std::map<std::string, std::string> defines;
    defines["NX"] = std::to_string(g.nx);
    defines["NY"] = std::to_string(g.ny);
    defines["NZ"] = std::to_string(g.nz);
    defines["NYH"] = std::to_string(g.nyHalf());
    defines["H"] = exact(g.h);
    defines["INV_H"] = exact(1.0 / g.h);
    defines["CELL_VOLUME"] = exact(g.cellVolume());
    defines["INV_VOLUME"] = exact(1.0 / g.cellVolume());
    defines["CHANNEL_HEIGHT"] = exact(g.lengthZ());
    defines["NUM_ATOMS"] = std::to_string(numAtoms_);
    defines["NUM_COUPLED"] = std::to_string(numCoupled_);
    defines["PADDED_SLOTS"] = std::to_string(slots);
    cl::Program program = cl_.createProgram(openclSELMSource, defines);
    kernels_ = std::make_unique<Kernels>();
    Kernels& k = *kernels_;
    k.fillNormals = cl::Kernel(program, "fillNormals");
    k.locateStencils = cl::Kernel(program, "locateStencils");
    k.interpolate = cl::Kernel(program, "interpolate");
    k.spreadScale = cl::Kernel(program, "spreadScale");
    k.spreadFixed = cl::Kernel(program, "spreadFixed");
    k.takeSpread = cl::Kernel(program, "takeSpread");
    k.divergence = cl::Kernel(program, "divergence");
    k.addGradient = cl::Kernel(program, "addGradient");
    k.scaleComponent = cl::Kernel(program, "scaleComponent");
    k.addScaledComponent = cl::Kernel(program, "addScaledComponent");
    k.applyHelmholtz = cl::Kernel(program, "applyHelmholtz");
    k.solveStokesModes = cl::Kernel(program, "solveStokesModes");
    k.solvePressureModes = cl::Kernel(program, "solvePressureModes");
    k.addSpectralForcing = cl::Kernel(program, "addSpectralForcing");
    k.kickToMidpoint = cl::Kernel(program, "kickToMidpoint");
    k.exchangeRightHandSide = cl::Kernel(program, "exchangeRightHandSide");
    k.startConjugateGradients = cl::Kernel(program, "startConjugateGradients");
    k.exchangeProduct = cl::Kernel(program, "exchangeProduct");
    k.conjugateGradientStep = cl::Kernel(program, "conjugateGradientStep");
    k.conjugateDirection = cl::Kernel(program, "conjugateDirection");
    k.sumTerms = cl::Kernel(program, "sumTerms");
    k.applyImpulse = cl::Kernel(program, "applyImpulse");
    k.driftToEnd = cl::Kernel(program, "driftToEnd");

    transforms_ = std::make_unique<DeviceXYTransforms>(cl_, g);
    initializeField(fluid_, "selmFluid");
    initializeField(share_, "selmFluidShare");
    initializeField(directionShare_, "selmDirectionShare");
    for (int c = 0; c < 3; c++)
        spectrum_[c].initialize<mm_double2>(cl_, (int) (g.numModes() * g.columnLength(c)), std::string("selmSpectrum") + "uvw"[c]);
    pressure_.initialize<double>(cl_, (int) g.numCells(), "selmPressure");
    pressureSpectrum_.initialize<mm_double2>(cl_, (int) (g.numModes() * g.nz), "selmPressureSpectrum");
    accumulator_.initialize<cl_long>(cl_, (int) (3 * g.numCells()), "selmSpreadAccumulator");
    cl_.clearBuffer(accumulator_);
    spreadScale_.initialize<double>(cl_, 1, "selmSpreadScale");

    // The pressure projection's factors (they depend on the grid only).
    {
        const ChannelTransforms hostTransforms(g);
        const PressureProjection projection(hostTransforms);
        std::vector<double> factors;
        for (const BandedLDLT& f : projection.modeFactors())
            factors.insert(factors.end(), f.rows().begin(), f.rows().end());
        pressureFactors_.initialize<double>(cl_, (int) factors.size(), "selmPressureFactors");
        pressureFactors_.upload(factors);
        const SpectralThermalForcing forcing(hostTransforms);
        for (int c = 0; c < 3; c++) {
            const GridArray& a = forcing.amplitudes(c);
            amplitude_[c].initialize<double>(cl_, (int) a.size(), std::string("selmForcingAmplitude") + "uvw"[c]);
            amplitude_[c].upload(std::vector<double>(a.begin(), a.end()));
            const std::vector<double> s = sineSynthesisMatrix(g.columnLength(c), c == 2);
            synthesis_[c].initialize<double>(cl_, (int) s.size(), std::string("selmSineSynthesis") + "uvw"[c]);
            synthesis_[c].upload(s);
        }
    }
    const std::vector<mm_int4> layout = spectralNormalLayout(g);
    normalLayout_.initialize<mm_int4>(cl_, (int) layout.size(), "selmForcingNormalLayout");
    normalLayout_.upload(layout);
    std::vector<double> edges(129), ratios(128);
    RandomStream::zigguratLayers(edges.data(), ratios.data());
    zigguratEdges_.initialize<double>(cl_, 129, "selmZigguratEdges");
    zigguratEdges_.upload(edges);
    zigguratRatios_.initialize<double>(cl_, 128, "selmZigguratRatios");
    zigguratRatios_.upload(ratios);
    fluidNormals_.initialize<double>(cl_, (int) g.numFaces(), "selmFluidNormals");
    particleNormals_.initialize<double>(cl_, std::max(3, 3 * numCoupled_), "selmParticleNormals");

    stencilIndex_.initialize<int>(cl_, slots * 24, "selmStencilIndex");
    stencilWeight_.initialize<double>(cl_, slots * 24, "selmStencilWeight");
    stencilCount_.initialize<int>(cl_, slots * 6, "selmStencilCount");
    squaredWeightSums_.initialize<double>(cl_, slots * 3, "selmSquaredWeightSums");
    for (OpenCLArray* a : {&midpoint_, &velocity_, &interpolated_, &rhs_, &diagonal_, &residual_, &precond_, &direction_, &solution_, &product_}) {
        a->initialize<double>(cl_, slots * 3, "selmSlotVector");
        cl_.clearBuffer(*a);
    }
    averaged_.initialize<double>(cl_, std::max(3, 3 * numAtoms_), "selmAveragedVelocities");
    cl_.clearBuffer(averaged_);
    terms_.initialize<double>(cl_, slots * 2, "selmReductionTerms");
    sums_.initialize<double>(cl_, 2, "selmReductionSums");
    flags_.initialize<int>(cl_, 2, "selmErrorFlags");
    cl_.clearBuffer(flags_);
    configure(params_);
    uploadFluid(host_->fluidVelocity());
}

void OpenCLIntegrateSELMChannelStepKernel::configure(const ChannelParameters& p) {
    // The Crank-Nicolson solve's factors, made by the core (alpha = rho/dt, beta = mu/2).
    const ChannelGrid& g = p.grid;
    ModeStokesSolver solver(g);
    solver.configure(p.fluidDensity / p.timeStep, 0.5 * p.fluidViscosity);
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
            vertical.resize(vertical.size() + (std::size_t) (g.nz - 1) * 3, 0.0);
    }
    if (!kappa2_.isInitialized()) {
        kappa2_.initialize<double>(cl_, (int) kappa2.size(), "selmModeKappa2");
        symbolA_.initialize<mm_double2>(cl_, (int) a.size(), "selmModeSymbolA");
        symbolB_.initialize<mm_double2>(cl_, (int) b.size(), "selmModeSymbolB");
        horizontalFactors_.initialize<double>(cl_, (int) horizontal.size(), "selmModeHorizontalFactors");
        verticalFactors_.initialize<double>(cl_, (int) std::max<std::size_t>(1, vertical.size()), "selmModeVerticalFactors");
    }
    kappa2_.upload(kappa2);
    symbolA_.upload(a);
    symbolB_.upload(b);
    horizontalFactors_.upload(horizontal);
    if (!vertical.empty())
        verticalFactors_.upload(vertical);
    params_ = p;
}

void OpenCLIntegrateSELMChannelStepKernel::uploadFluid(const FaceField& f) {
    // Host faces by column ([(i Ny + j) len + k]) into z planes ([(k Nx + i) Ny + j]).
    const ChannelGrid& g = params_.grid;
    for (int c = 0; c < 3; c++) {
        const int len = g.columnLength(c);
        std::vector<double> planes(g.numComponent(c));
        for (int i = 0; i < g.nx; i++)
            for (int j = 0; j < g.ny; j++)
                for (int k = 0; k < len; k++)
                    planes[((std::size_t) k * g.nx + i) * g.ny + j] = f[c][g.index(c, i, j, k)];
        fluid_.comp[c].upload(planes);
    }
}

FaceField OpenCLIntegrateSELMChannelStepKernel::downloadFluid() const {
    const ChannelGrid& g = params_.grid;
    FaceField f(g);
    for (int c = 0; c < 3; c++) {
        const int len = g.columnLength(c);
        std::vector<double> planes;
        fluid_.comp[c].download(planes);
        for (int i = 0; i < g.nx; i++)
            for (int j = 0; j < g.ny; j++)
                for (int k = 0; k < len; k++)
                    f[c][g.index(c, i, j, k)] = planes[((std::size_t) k * g.nx + i) * g.ny + j];
    }
    return f;
}

void OpenCLIntegrateSELMChannelStepKernel::fillNormals(std::uint32_t stream, int count, OpenCLArray& out) {
    const std::uint32_t k0 = (std::uint32_t) seed_, k1 = (std::uint32_t) (seed_ >> 32);
    const std::uint32_t s0 = (std::uint32_t) stepCount_, s1 = (std::uint32_t) (stepCount_ >> 32);
    setArgs(kernels_->fillNormals, out, count, stream, s0, s1, k0, k1, zigguratEdges_, zigguratRatios_);
    cl_.executeKernel(kernels_->fillNormals, count);
}

void OpenCLIntegrateSELMChannelStepKernel::interpolate(DeviceField& f, OpenCLArray& out) {
    setArgs(kernels_->interpolate, f.comp[0], f.comp[1], f.comp[2], cl_.getVelm(), cl_.getPaddedNumAtoms(), stencilIndex_, stencilWeight_, stencilCount_, out);
    cl_.executeKernel(kernels_->interpolate, cl_.getPaddedNumAtoms());
}

void OpenCLIntegrateSELMChannelStepKernel::spread(OpenCLArray& q, DeviceField& out, bool overwrite) {
    Kernels& k = *kernels_;
    setArgs(k.spreadScale, q, 3 * cl_.getPaddedNumAtoms(), spreadScale_, LocalBytes{ReductionSize * sizeof(double)});
    cl_.executeKernel(k.spreadScale, ReductionSize, ReductionSize);
    setArgs(k.spreadFixed, q, cl_.getVelm(), stencilIndex_, stencilWeight_, stencilCount_, spreadScale_, accumulator_);
    cl_.executeKernel(k.spreadFixed, numAtoms_);
    setArgs(k.takeSpread, accumulator_, spreadScale_, overwrite ? 1 : 0, out.comp[0], out.comp[1], out.comp[2]);
    cl_.executeKernel(k.takeSpread, (int) (3 * params_.grid.numCells()));
}

void OpenCLIntegrateSELMChannelStepKernel::project(DeviceField& f) {
    // P u = u + G (-Lc)^+ D u; the pressure factors carry the transforms' normalisation.
    Kernels& k = *kernels_;
    const int cells = (int) params_.grid.numCells(), nz = params_.grid.nz;
    setArgs(k.divergence, f.comp[0], f.comp[1], f.comp[2], pressure_);
    cl_.executeKernel(k.divergence, cells);
    transforms_->forward(nz, pressure_.getDeviceBuffer(), pressureSpectrum_.getDeviceBuffer());
    setArgs(k.solvePressureModes, pressureSpectrum_, pressureFactors_);
    cl_.executeKernel(k.solvePressureModes, (int) params_.grid.numModes());
    transforms_->inverse(nz, pressureSpectrum_.getDeviceBuffer(), pressure_.getDeviceBuffer());
    setArgs(k.addGradient, pressure_, f.comp[0], f.comp[1], f.comp[2]);
    cl_.executeKernel(k.addGradient, cells);
}

void OpenCLIntegrateSELMChannelStepKernel::sumTerms(double sums[2]) {
    setArgs(kernels_->sumTerms, terms_, sums_, LocalBytes{ReductionSize * sizeof(double)});
    cl_.executeKernel(kernels_->sumTerms, ReductionSize, ReductionSize);
    sums_.download(sums, true);
}

// The exchange's vectors on the device, by slot, with their fused passes (the device kernels of exchange.cl, each
// writing its two dot products' terms per slot; sumTerms adds them in a fixed order and reads them back): the
// core's conjugate-gradient iteration (ConjugateGradients.h) with A = I + c W, M = the Jacobi diagonal, the same
// as ImpulseSolver's. The fluid share P Lambda dp follows the solution from the directions' shares.
struct OpenCLIntegrateSELMChannelStepKernel::ExchangeSpace {
    OpenCLIntegrateSELMChannelStepKernel& s;
    Kernels& k;
    const double c;
    const int numFacesPerComponent[3];

    ExchangeSpace(OpenCLIntegrateSELMChannelStepKernel& kernel, double c)
        : s(kernel), k(*kernel.kernels_), c(c),
          numFacesPerComponent{(int) kernel.params_.grid.numComponent(0), (int) kernel.params_.grid.numComponent(1),
                               (int) kernel.params_.grid.numComponent(2)} {}

    std::array<double, 2> start() {
        setArgs(k.startConjugateGradients, s.rhs_, s.cl_.getVelm(), c, s.params_.fluidDensity, s.squaredWeightSums_, s.diagonal_, s.residual_,
                s.precond_, s.direction_, s.solution_, s.terms_);
        s.cl_.executeKernel(k.startConjugateGradients, s.cl_.getPaddedNumAtoms());
        std::array<double, 2> sums;
        s.sumTerms(sums.data());
        for (int c3 = 0; c3 < 3; c3++)
            s.cl_.clearBuffer(s.share_.comp[c3]);
        return sums;
    }

    double applyOperator() {
        s.spread(s.direction_, s.directionShare_, true);
        s.project(s.directionShare_);
        s.interpolate(s.directionShare_, s.interpolated_);
        setArgs(k.exchangeProduct, s.direction_, s.interpolated_, s.cl_.getVelm(), c, 1.0 / s.params_.fluidDensity, s.product_, s.terms_);
        s.cl_.executeKernel(k.exchangeProduct, s.cl_.getPaddedNumAtoms());
        double sums[2];
        s.sumTerms(sums);
        return sums[0];
    }

    std::array<double, 2> advance(double alpha) {
        setArgs(k.conjugateGradientStep, alpha, s.direction_, s.product_, s.diagonal_, s.solution_, s.residual_, s.precond_, s.terms_);
        s.cl_.executeKernel(k.conjugateGradientStep, s.cl_.getPaddedNumAtoms());
        for (int c3 = 0; c3 < 3; c3++) {
            setArgs(k.addScaledComponent, s.share_.comp[c3], alpha, s.directionShare_.comp[c3], numFacesPerComponent[c3]);
            s.cl_.executeKernel(k.addScaledComponent, numFacesPerComponent[c3]);
        }
        std::array<double, 2> sums;
        s.sumTerms(sums.data());
        return sums;
    }

    void newDirection(double beta) {
        setArgs(k.conjugateDirection, beta, s.precond_, s.direction_);
        s.cl_.executeKernel(k.conjugateDirection, 3 * s.cl_.getPaddedNumAtoms());
    }
};

void OpenCLIntegrateSELMChannelStepKernel::midpointExchange() {
    // (I + x W / 2) dp = -x (v - Gamma u) + sqrt(2 kT x) xi by preconditioned conjugate gradients (the core's
    // MidpointExchange and ImpulseSolver: the same iteration, over ExchangeSpace's device passes), then v += dp / m
    // and u -= P Lambda dp / rho.
    Kernels& k = *kernels_;
    lastIterations_ = 0;
    if (numCoupled_ == 0)
        return;
    const double x = params_.drag * params_.timeStep, kT = params_.kT(), c = 0.5 * x;
    const double noiseAmplitude = std::sqrt(2.0 * kT * params_.drag * params_.timeStep);
    if (kT > 0.0)
        fillNormals(StepNoise::ParticleImpulse, 3 * numCoupled_, particleNormals_);
    interpolate(fluid_, interpolated_);
    setArgs(k.exchangeRightHandSide, velocity_, interpolated_, x, kT > 0.0 ? noiseAmplitude : 0.0, particleNormals_, cl_.getAtomIndexArray(),
            coupledRank_, cl_.getVelm(), rhs_);
    cl_.executeKernel(k.exchangeRightHandSide, cl_.getPaddedNumAtoms());
    ExchangeSpace space(*this, c);
    const ConjugateGradientResult result = conjugateGradients(space, params_.exchangeTolerance, ImpulseSolver::MaxIterations);
    if (result.status != ConjugateGradientResult::Status::Converged)
        throw OpenMMException("SELMChannelIntegrator: " + ImpulseSolver::failureMessage(result, params_.exchangeTolerance));
    if (result.iterations == 0)
        return;
    lastIterations_ = result.iterations;
    setArgs(k.applyImpulse, solution_, cl_.getVelm(), velocity_);
    cl_.executeKernel(k.applyImpulse, numAtoms_);
    for (int c3 = 0; c3 < 3; c3++) {
        setArgs(k.addScaledComponent, fluid_.comp[c3], -1.0 / params_.fluidDensity, share_.comp[c3], (int) params_.grid.numComponent(c3));
        cl_.executeKernel(k.addScaledComponent, (int) params_.grid.numComponent(c3));
    }
}

void OpenCLIntegrateSELMChannelStepKernel::fluidStep() {
    // Crank-Nicolson with the exact Stokes solve, mode by mode (the core's CrankNicolsonStokesFluid::advance with a
    // mode-space generator): transforms of u, the Helmholtz operator and the forcing in mode space, the solve,
    // transforms back.
    Kernels& k = *kernels_;
    const ChannelGrid& g = params_.grid;
    const double rhoOverDt = params_.fluidDensity / params_.timeStep, halfViscosity = 0.5 * params_.fluidViscosity, kT = params_.kT();
    for (int c = 0; c < 3; c++)
        transforms_->forward(g.columnLength(c), fluid_.comp[c].getDeviceBuffer(), spectrum_[c].getDeviceBuffer());
    setArgs(k.applyHelmholtz, spectrum_[0], spectrum_[1], spectrum_[2], kappa2_, rhoOverDt, halfViscosity);
    cl_.executeKernel(k.applyHelmholtz, (int) (3 * g.numModes()));
    if (kT > 0.0) {
        fillNormals(StepNoise::FluidForcing, (int) g.numFaces(), fluidNormals_);
        // Covariance 2 kT mu (-Lf) / (h^3 dt) (Eq. 46); r2c of the synthesised field is Nx Ny times its c2r input.
        const double scale = std::sqrt(2.0 * kT * params_.fluidViscosity / (g.cellVolume() * params_.timeStep)) * ((double) g.nx * g.ny);
        for (int c = 0; c < 3; c++) {
            setArgs(k.addSpectralForcing, spectrum_[c], g.columnLength(c), fluidNormals_, amplitude_[c], normalLayout_, c * (int) g.numModes(),
                    synthesis_[c], scale);
            cl_.executeKernel(k.addSpectralForcing, (int) (g.numModes() * g.columnLength(c)));
        }
    }
    setArgs(k.solveStokesModes, spectrum_[0], spectrum_[1], spectrum_[2], kappa2_, symbolA_, symbolB_, horizontalFactors_, verticalFactors_);
    cl_.executeKernel(k.solveStokesModes, (int) g.numModes());
    const double norm = 1.0 / ((double) g.nx * g.ny);
    for (int c = 0; c < 3; c++) {
        transforms_->inverse(g.columnLength(c), spectrum_[c].getDeviceBuffer(), fluid_.comp[c].getDeviceBuffer());
        setArgs(k.scaleComponent, fluid_.comp[c], (int) g.numComponent(c), norm, flags_, (int) FluidNotFinite);
        cl_.executeKernel(k.scaleComponent, (int) g.numComponent(c));
    }
}

void OpenCLIntegrateSELMChannelStepKernel::throwIfFlagged() {
    int flags[2];
    flags_.download(flags, true);
    if (flags[0] == 0)
        return;
    cl_.clearBuffer(flags_);
    std::ostringstream m;
    const int particle = flags[1];
    if (flags[0] & (OutsideAtStart | OutsideAtMidpoint | OutsideAtEnd)) {
        const char* when = (flags[0] & OutsideAtStart) ? "at the start of the step" : (flags[0] & OutsideAtMidpoint) ? "at the midpoint of the step" : "at the end of the step";
        m << "SELMChannelIntegrator: particle " << particle << " is outside the channel " << when << " (step " << stepCount_
          << "), but coupled particles must stay within 0 < z < " << params_.grid.lengthZ()
          << " nm (walls at z = 0 and z = Nz*h). Keep particles off the walls with a wall repulsion (CustomExternalForce) or use a smaller step.";
    } else if (flags[0] & NotFinite) {
        m << "SELMChannelIntegrator: the simulation became unstable at step " << stepCount_ << ": particle " << particle
          << " has a position or velocity that is not finite. Check the forces and the step size.";
    } else {
        m << "SELMChannelIntegrator: the simulation became unstable at step " << stepCount_ << ": the fluid velocity is not finite";
    }
    throw OpenMMException(m.str());
}

void OpenCLIntegrateSELMChannelStepKernel::execute(OpenMM::ContextImpl& context, const SELMChannelIntegrator& integrator) {
    const auto start = std::chrono::steady_clock::now();
    const ChannelParameters p = channelParameters(integrator);
    if (!(p == params_)) {
        p.validate();
        checkSupported(p);
        host_->setParameters(p);  // refuses a change of grid
        configure(p);
    }
    Vec3 box[3];
    cl_.getPeriodicBoxVectors(box[0], box[1], box[2]);
    checkBoxMatchesGrid(box, params_.grid);
    Kernels& k = *kernels_;
    const double dt = params_.timeStep;
    // B and A to the midpoint, the kernels located there.
    // posq and velm in OpenMM's precision (real4, mixed4); in mixed precision a position is posq + posqCorrection.
    OpenCLArray& posqCorrection = cl_.getUseMixedPrecision() ? cl_.getPosqCorrection() : cl_.getPosq();
    setArgs(k.kickToMidpoint, cl_.getPosq(), posqCorrection, cl_.getVelm(), cl_.getLongForceBuffer(), cl_.getPaddedNumAtoms(), dt, cl_.getAtomIndexArray(), midpoint_,
            velocity_, averaged_, flags_);
    cl_.executeKernel(k.kickToMidpoint, cl_.getPaddedNumAtoms());
    setArgs(k.locateStencils, midpoint_, cl_.getVelm(), numAtoms_, stencilIndex_, stencilWeight_, stencilCount_, squaredWeightSums_);
    cl_.executeKernel(k.locateStencils, numAtoms_);
    // O: the exchange, then the fluid; A to the end of the step.
    midpointExchange();
    fluidStep();
    setArgs(k.driftToEnd, cl_.getPosq(), posqCorrection, cl_.getVelm(), dt, cl_.getAtomIndexArray(), midpoint_, velocity_, averaged_, flags_);
    cl_.executeKernel(k.driftToEnd, numAtoms_);
    throwIfFlagged();
    stepCount_++;
    cl_.setTime(cl_.getTime() + dt);
    cl_.setStepCount(cl_.getStepCount() + 1);
    cl_.reorderAtoms();
    stepSeconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    profiledSteps_++;
}

double OpenCLIntegrateSELMChannelStepKernel::computeKineticEnergy(OpenMM::ContextImpl& context, const SELMChannelIntegrator& integrator) {
    // velm holds doubles in double and mixed precision, floats in single.
    std::vector<Vec3> v(numAtoms_);
    if (cl_.getUseDoublePrecision() || cl_.getUseMixedPrecision()) {
        std::vector<mm_double4> velm;
        cl_.getVelm().download(velm);
        for (int p = 0; p < numAtoms_; p++)
            v[p] = Vec3(velm[p].x, velm[p].y, velm[p].z);
    } else {
        std::vector<OpenMM::mm_float4> velm;
        cl_.getVelm().download(velm);
        for (int p = 0; p < numAtoms_; p++)
            v[p] = Vec3(velm[p].x, velm[p].y, velm[p].z);
    }
    const std::vector<int>& order = cl_.getAtomIndex();
    double sum = 0.0;
    for (int p = 0; p < numAtoms_; p++) {
        const double m = masses_[order[p]];
        if (m > 0.0)
            sum += 0.5 * m * v[p].dot(v[p]);
    }
    return sum;
}

void OpenCLIntegrateSELMChannelStepKernel::getFluidVelocity(std::vector<double>& u, std::vector<double>& v, std::vector<double>& w) const {
    const FaceField f = downloadFluid();
    u.assign(f[0].begin(), f[0].end());
    v.assign(f[1].begin(), f[1].end());
    w.assign(f[2].begin(), f[2].end());
}

void OpenCLIntegrateSELMChannelStepKernel::setFluidVelocity(const std::vector<double>& u, const std::vector<double>& v, const std::vector<double>& w) {
    FaceField f;
    f[0].assign(u.begin(), u.end());
    f[1].assign(v.begin(), v.end());
    f[2].assign(w.begin(), w.end());
    host_->setFluidVelocity(f);  // checks the sizes and projects, as on the host platforms
    uploadFluid(host_->fluidVelocity());
}

double OpenCLIntegrateSELMChannelStepKernel::computeFluidKineticEnergy() const {
    const FaceField f = downloadFluid();
    return 0.5 * params_.fluidDensity * params_.grid.cellVolume() * dot(f, f);
}

void OpenCLIntegrateSELMChannelStepKernel::getStepAveragedVelocities(std::vector<Vec3>& velocities) const {
    std::vector<double> a(std::max(3, 3 * numAtoms_));
    averaged_.download(a);
    velocities.resize(numAtoms_);
    for (int i = 0; i < numAtoms_; i++)
        velocities[i] = Vec3(a[3 * i], a[3 * i + 1], a[3 * i + 2]);
}

std::map<std::string, double> OpenCLIntegrateSELMChannelStepKernel::getStepProfile() const {
    const double steps = (double) profiledSteps_;
    return {{"steps", steps}, {"step", profiledSteps_ > 0 ? stepSeconds_ / steps : 0.0}};
}

void OpenCLIntegrateSELMChannelStepKernel::computeSteadyVelocities(OpenMM::ContextImpl& context, const std::vector<Vec3>& forces,
                                                                   std::vector<Vec3>& velocities) const {
    // A query, not a step: the core's steady solve on the host at the current positions.
    std::vector<Vec3> positions;
    context.getPositions(positions);
    host_->steadyVelocities(positions, forces, velocities);
}

void OpenCLIntegrateSELMChannelStepKernel::createCheckpoint(OpenMM::ContextImpl& context, std::ostream& stream) const {
    host_->adoptState(downloadFluid(), stepCount_);
    host_->writeCheckpoint(stream);
}

void OpenCLIntegrateSELMChannelStepKernel::loadCheckpoint(OpenMM::ContextImpl& context, std::istream& stream) {
    host_->readCheckpoint(stream);
    seed_ = host_->seed();
    stepCount_ = host_->stepCount();
    uploadFluid(host_->fluidVelocity());
}
