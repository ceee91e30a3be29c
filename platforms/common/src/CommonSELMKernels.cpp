#include "CommonSELMKernels.h"
#include "ReferenceSELMKernels.h"
#include "internal/ChannelParametersFromIntegrator.h"
#include "openmm/OpenMMException.h"
#include "openmm/common/ContextSelector.h"
#include "openmm/internal/ContextImpl.h"
#include "openmm/internal/OSRngSeed.h"
#include <chrono>

using namespace SELM;
using OpenMM::OpenMMException;
using OpenMM::Vec3;

CommonIntegrateSELMChannelStepKernel::CommonIntegrateSELMChannelStepKernel(std::string name, const OpenMM::Platform& platform, OpenMM::ComputeContext& context,
                                                                           DeviceXYTransformsFactory makeTransforms, std::string deviceName)
    : IntegrateSELMChannelStepKernel(name, platform), cc_(context), makeTransforms_(std::move(makeTransforms)), deviceName_(std::move(deviceName)) {}

CommonIntegrateSELMChannelStepKernel::~CommonIntegrateSELMChannelStepKernel() = default;

void CommonIntegrateSELMChannelStepKernel::checkDevice(const std::string& deviceName, bool doublePrecision, bool longAtomics, const std::string& precision) {
    // The fluid, the exchange and the coupling are double precision in every Precision (docs/opencl.md): the device
    // needs doubles even where OpenMM's own single-precision kernels would not; the fixed-point spreading needs 64-bit
    // atomics (as OpenMM judges them: some NVIDIA drivers have them without listing the extension).
    std::vector<std::string> missing;
    if (!doublePrecision)
        missing.push_back("cl_khr_fp64");
    if (!longAtomics)
        missing.push_back("cl_khr_int64_base_atomics");
    if (missing.empty())
        return;
    const std::string what = missing[0] + (missing.size() > 1 ? " and " + missing[1] : std::string());
    throw OpenMMException("SELMChannelIntegrator: the device '" + deviceName + "' lacks " + what + " (double precision and 64-bit atomics), which the " +
                          "SELM step needs in every Precision (asked for: '" + precision +
                          "'): it keeps the fluid, the drag exchange and the coupling in double precision and spreads in 64-bit fixed point. "
                          "Use a device that has them (OpenCLPlatformIndex, DeviceIndex) or the CPU or Reference platform.");
}

void CommonIntegrateSELMChannelStepKernel::initialize(const OpenMM::System& system, const SELMChannelIntegrator& integrator) {
    cc_.initializeContexts();
    OpenMM::ContextSelector selector(cc_);
    if (system.getNumConstraints() > 0)
        throw OpenMMException("SELMChannelIntegrator: the System has " + std::to_string(system.getNumConstraints()) +
                              " constraints; constraints are not supported (use a stiff HarmonicBondForce instead)");
    std::vector<double> masses(system.getNumParticles());
    for (int i = 0; i < system.getNumParticles(); i++) {
        if (system.isVirtualSite(i))
            throw OpenMMException("SELMChannelIntegrator: particle " + std::to_string(i) + " is a virtual site; virtual sites are not supported");
        masses[i] = system.getParticleMass(i);
    }
    const std::string precision = cc_.getUseDoublePrecision() ? "double" : cc_.getUseMixedPrecision() ? "mixed" : "single";
    checkDevice(deviceName_, cc_.getSupportsDoublePrecision(), cc_.getSupports64BitGlobalAtomics(), precision);
    const ChannelParameters params = channelParameters(integrator);
    params.validate();
    Vec3 box[3];
    system.getDefaultPeriodicBoxVectors(box[0], box[1], box[2]);
    checkBoxMatchesGrid(box, params.grid);
    const int seed = (integrator.getRandomNumberSeed() == 0 ? osrngseed() : integrator.getRandomNumberSeed());
    dynamics_ = std::make_unique<ChannelDynamics>(params, masses, (std::uint64_t) (std::uint32_t) seed,
                                                  [&](const ChannelParameters& p, const CoupledParticles& particles) {
                                                      auto backend = std::make_unique<ComputeStepBackend>(cc_, makeTransforms_, p, particles);
                                                      backend_ = backend.get();
                                                      return backend;
                                                  });
}

void CommonIntegrateSELMChannelStepKernel::execute(OpenMM::ContextImpl& context, const SELMChannelIntegrator& integrator) {
    const auto start = std::chrono::steady_clock::now();
    OpenMM::ContextSelector selector(cc_);
    dynamics_->setParameters(channelParameters(integrator));
    Vec3 box[3];
    cc_.getPeriodicBoxVectors(box[0], box[1], box[2]);
    checkBoxMatchesGrid(box, dynamics_->parameters().grid);
    dynamics_->step();
    cc_.setTime(cc_.getTime() + integrator.getStepSize());
    cc_.setStepCount(cc_.getStepCount() + 1);
    cc_.reorderAtoms();
    stepSeconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    profiledSteps_++;
}

double CommonIntegrateSELMChannelStepKernel::computeKineticEnergy(OpenMM::ContextImpl& context, const SELMChannelIntegrator& integrator) {
    return dynamics_->particleKineticEnergy();
}

void CommonIntegrateSELMChannelStepKernel::getFluidVelocity(std::vector<double>& u, std::vector<double>& v, std::vector<double>& w) const {
    toComponents(dynamics_->fluidVelocity(), u, v, w);
}

void CommonIntegrateSELMChannelStepKernel::setFluidVelocity(const std::vector<double>& u, const std::vector<double>& v, const std::vector<double>& w) {
    dynamics_->setFluidVelocity(fromComponents(u, v, w));
}

double CommonIntegrateSELMChannelStepKernel::computeFluidKineticEnergy() const { return dynamics_->fluidKineticEnergy(); }

int CommonIntegrateSELMChannelStepKernel::getLastExchangeIterations() const { return dynamics_->lastExchangeIterations(); }

void CommonIntegrateSELMChannelStepKernel::getStepAveragedVelocities(std::vector<Vec3>& velocities) const { dynamics_->stepAveragedVelocities(velocities); }

std::map<std::string, double> CommonIntegrateSELMChannelStepKernel::getStepProfile() const {
    const double steps = (double) profiledSteps_, perStep = (profiledSteps_ > 0 ? 1.0 / steps : 0.0);
    return {{"steps", steps}, {"step", stepSeconds_ * perStep}, {"synchronisations", backend_->synchronisations() * perStep}};
}

void CommonIntegrateSELMChannelStepKernel::computeSteadyVelocities(OpenMM::ContextImpl& context, const std::vector<Vec3>& forces,
                                                                   std::vector<Vec3>& velocities) const {
    dynamics_->steadyVelocities(forces, velocities);
}

void CommonIntegrateSELMChannelStepKernel::getWallShearStress(Vec3& lower, Vec3& upper) const { dynamics_->wallShearStress(lower, upper); }

void CommonIntegrateSELMChannelStepKernel::getFlow(Vec3& bodyForce, Vec3& lowerWall, Vec3& upperWall) const {
    flowSettings(dynamics_->parameters().flow, bodyForce, lowerWall, upperWall);
}

void CommonIntegrateSELMChannelStepKernel::createCheckpoint(OpenMM::ContextImpl& context, std::ostream& stream) const {
    dynamics_->writeCheckpoint(stream);
}

void CommonIntegrateSELMChannelStepKernel::loadCheckpoint(OpenMM::ContextImpl& context, std::istream& stream) { dynamics_->readCheckpoint(stream); }
