#include "SELMChannelIntegrator.h"
#include "SELMKernels.h"
#include "openmm/Context.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ContextImpl.h"
#include "internal/CoreErrors.h"
#include "selm/ChannelParameters.h"
#include "selm/SchemeNames.h"
#include "selm/StepProfile.h"
#include <cmath>
#include <sstream>

using namespace SELM;
using OpenMM::ContextImpl;
using OpenMM::OpenMMException;

SELMChannelIntegrator::SELMChannelIntegrator(double stepSize, double temperature, const std::vector<int>& gridSize, double gridSpacing,
                                             double fluidDensity, double fluidViscosity, double drag)
    : exchangeTolerance(1e-6), fluidScheme("crank-nicolson"), exchangeScheme("midpoint"), kernelName("peskin4"), thermalForcing("spectral"),
      fluidStepOverlap("auto"), deterministicTransforms(false), randomNumberSeed(0) {
    setStepSize(stepSize);
    setTemperature(temperature);
    setGridSize(gridSize);
    setGridSpacing(gridSpacing);
    setFluidDensity(fluidDensity);
    setFluidViscosity(fluidViscosity);
    setDrag(drag);
    setConstraintTolerance(1e-5);
}

void SELMChannelIntegrator::setStepSize(double size) {
    callCore([&] { ParameterChecks::positive("stepSize", size, "ps"); });
    Integrator::setStepSize(size);
}

void SELMChannelIntegrator::setTemperature(double t) {
    callCore([&] { ParameterChecks::nonNegative("temperature", t, "K"); });
    temperature = t;
}

// The grid sizes the Context's fluid, its FFTW plans and its solvers; a Context cannot adopt another one (as OpenMM's
// CustomIntegrator refuses new computations once bound). The physical parameters (stepSize, temperature, ...) and
// the schemes may change between steps, as with OpenMM's integrators.
void SELMChannelIntegrator::refuseGridChangeWhenBound(const std::string& what) const {
    throw OpenMMException("SELMChannelIntegrator: cannot change the grid of an integrator bound to a Context (" + what +
                              "); create a new Context (and integrator) for another grid");
}

void SELMChannelIntegrator::setGridSize(const std::vector<int>& n) {
    if (n.size() != 3)
        throw OpenMMException("SELMChannelIntegrator: gridSize must have three entries (Nx, Ny, Nz), got " + std::to_string(n.size()));
    callCore([&] { ParameterChecks::gridSize(n[0], n[1], n[2]); });
    if (context != nullptr && n != gridSize) {
        std::ostringstream m;
        m << "gridSize (" << gridSize[0] << ", " << gridSize[1] << ", " << gridSize[2] << ") -> (" << n[0] << ", " << n[1] << ", " << n[2] << ")";
        refuseGridChangeWhenBound(m.str());
    }
    gridSize = n;
}

void SELMChannelIntegrator::setGridSpacing(double h) {
    callCore([&] { ParameterChecks::gridSpacing(h); });
    if (context != nullptr && h != gridSpacing) {
        std::ostringstream m;
        m << "gridSpacing " << gridSpacing << " -> " << h << " nm";
        refuseGridChangeWhenBound(m.str());
    }
    gridSpacing = h;
}

void SELMChannelIntegrator::setFluidDensity(double rho) {
    callCore([&] { ParameterChecks::positive("fluidDensity", rho, "Da/nm^3"); });
    fluidDensity = rho;
}

void SELMChannelIntegrator::setFluidViscosity(double mu) {
    callCore([&] { ParameterChecks::positive("fluidViscosity", mu, "Da/(nm ps)"); });
    fluidViscosity = mu;
}

void SELMChannelIntegrator::setDrag(double upsilon) {
    callCore([&] { ParameterChecks::positive("drag", upsilon, "Da/ps"); });
    drag = upsilon;
}

void SELMChannelIntegrator::checkParticleIndex(const char* method, int index) const {
    const int numParticles = (context != nullptr ? context->getSystem().getNumParticles() : -1);
    if (index >= 0 && (numParticles < 0 || index < numParticles))
        return;
    std::ostringstream m;
    m << "SELMChannelIntegrator." << method << ": particle index " << index << " is out of range; ";
    if (numParticles < 0)
        m << "it must be >= 0 (a particle's index in the System)";
    else
        m << "the System has " << numParticles << " particles (indices 0 to " << numParticles - 1 << ")";
    throw OpenMMException(m.str());
}

void SELMChannelIntegrator::setParticleDrag(int index, double upsilon) {
    checkParticleIndex("setParticleDrag", index);
    callCore([&] { ParameterChecks::positive("particleDrag(" + std::to_string(index) + ")", upsilon, "Da/ps"); });
    particleDrags[index] = upsilon;
}

double SELMChannelIntegrator::getParticleDrag(int index) const {
    checkParticleIndex("getParticleDrag", index);
    const auto own = particleDrags.find(index);
    return own != particleDrags.end() ? own->second : drag;
}

void SELMChannelIntegrator::setFluidScheme(const std::string& scheme) {
    callCore([&] { fluidSchemes().parse(scheme); });
    fluidScheme = scheme;
}

void SELMChannelIntegrator::setExchangeScheme(const std::string& scheme) {
    callCore([&] { exchangeSchemes().parse(scheme); });
    exchangeScheme = scheme;
}

void SELMChannelIntegrator::setKernel(const std::string& kernel) {
    callCore([&] { kernels().parse(kernel); });
    kernelName = kernel;
}

void SELMChannelIntegrator::setThermalForcing(const std::string& generator) {
    callCore([&] { thermalForcings().parse(generator); });
    thermalForcing = generator;
}

void SELMChannelIntegrator::setFluidStepOverlap(const std::string& overlap) {
    callCore([&] { fluidStepOverlaps().parse(overlap); });
    fluidStepOverlap = overlap;
}

std::vector<std::string> SELMChannelIntegrator::getSchemeNames(const std::string& setting) {
    std::vector<std::string> names;
    for (const auto& option : callCore([&] { return schemeOptions(setting); }))
        names.push_back(option.first);
    return names;
}

std::string SELMChannelIntegrator::getSchemeDescription(const std::string& setting, const std::string& name) {
    for (const auto& option : callCore([&] { return schemeOptions(setting); }))
        if (option.first == name)
            return option.second;
    throw OpenMMException("SELMChannelIntegrator: " + setting + " has no option '" + name + "'");
}

namespace {
// A tangential vector of the flow's settings: finite, with z = 0.
void checkTangential(const std::string& name, const OpenMM::Vec3& value, const std::string& unit, const std::string& why) {
    for (int c = 0; c < 3; c++)
        if (!std::isfinite(value[c]) || (c == 2 && value[c] != 0.0)) {
            std::ostringstream m;
            m << "SELMChannelIntegrator: " << name << " = (" << value[0] << ", " << value[1] << ", " << value[2] << ") " << unit << " is not allowed; ";
            if (c == 2 && std::isfinite(value[c]))
                m << "its z component must be 0 (" << why << ")";
            else
                m << "its components must be finite numbers";
            throw OpenMMException(m.str());
        }
}
} // namespace

void SELMChannelIntegrator::setFluidBodyForce(const OpenMM::Vec3& force) {
    checkTangential("fluidBodyForce", force, "kJ/mol/nm^4", "the walls take a force across the channel up as pressure");
    fluidBodyForce = force;
}

void SELMChannelIntegrator::setWallVelocities(const OpenMM::Vec3& lower, const OpenMM::Vec3& upper) {
    checkTangential("lowerWallVelocity", lower, "nm/ps", "a wall moves in its own plane");
    checkTangential("upperWallVelocity", upper, "nm/ps", "a wall moves in its own plane");
    lowerWallVelocity = lower;
    upperWallVelocity = upper;
}

void SELMChannelIntegrator::getWallShearStress(OpenMM::Vec3& lower, OpenMM::Vec3& upper) const {
    requireContext("getWallShearStress");
    callCore([&] { kernel.getAs<const IntegrateSELMChannelStepKernel>().getWallShearStress(lower, upper); });
}

void SELMChannelIntegrator::setExchangeTolerance(double tolerance) {
    if (!(tolerance > 0.0 && tolerance < 1.0)) {
        std::ostringstream m;
        m << "SELMChannelIntegrator: exchangeTolerance = " << tolerance << " is not allowed; it must lie in (0, 1)";
        throw OpenMMException(m.str());
    }
    exchangeTolerance = tolerance;
}

void SELMChannelIntegrator::initialize(ContextImpl& contextRef) {
    if (owner != nullptr && &contextRef.getOwner() != owner)
        throw OpenMMException("This Integrator is already bound to a context");
    forceSeconds = 0.0;
    context = &contextRef;
    owner = &contextRef.getOwner();
    kernel = context->getPlatform().createKernel(IntegrateSELMChannelStepKernel::Name(), contextRef);
    callCore([&] { kernel.getAs<IntegrateSELMChannelStepKernel>().initialize(contextRef.getSystem(), *this); });
}

void SELMChannelIntegrator::cleanup() { kernel = OpenMM::Kernel(); }

std::vector<std::string> SELMChannelIntegrator::getKernelNames() { return {IntegrateSELMChannelStepKernel::Name()}; }

double SELMChannelIntegrator::computeKineticEnergy() {
    return callCore([&] { return kernel.getAs<IntegrateSELMChannelStepKernel>().computeKineticEnergy(*context, *this); });
}

void SELMChannelIntegrator::requireContext(const char* method) const {
    if (context == nullptr)
        throw OpenMMException(std::string("SELMChannelIntegrator.") + method + ": the integrator is not bound to a Context yet");
}

void SELMChannelIntegrator::step(int steps) {
    requireContext("step");
    IntegrateSELMChannelStepKernel& stepKernel = kernel.getAs<IntegrateSELMChannelStepKernel>();
    // A kernel may leave part of a step running while OpenMM computes the next step's forces; it is completed
    // before step() returns, also when a step fails (the first failure is the one reported).
    callCore([&] {
        try {
            for (int i = 0; i < steps; ++i) {
                context->updateContextState();
                {
                    const Stopwatch watch(forceSeconds);
                    context->calcForcesAndEnergy(true, false, getIntegrationForceGroups());
                }
                stepKernel.execute(*context, *this);
            }
        } catch (...) {
            try {
                stepKernel.finishSteps();
            } catch (...) {
            }
            throw;
        }
        stepKernel.finishSteps();
    });
}

void SELMChannelIntegrator::getFluidVelocity(std::vector<double>& u, std::vector<double>& v, std::vector<double>& w) const {
    requireContext("getFluidVelocity");
    callCore([&] { kernel.getAs<const IntegrateSELMChannelStepKernel>().getFluidVelocity(u, v, w); });
}

void SELMChannelIntegrator::setFluidVelocity(const std::vector<double>& u, const std::vector<double>& v, const std::vector<double>& w) {
    requireContext("setFluidVelocity");
    callCore([&] { kernel.getAs<IntegrateSELMChannelStepKernel>().setFluidVelocity(u, v, w); });
}

double SELMChannelIntegrator::getFluidKineticEnergy() const {
    requireContext("getFluidKineticEnergy");
    return callCore([&] { return kernel.getAs<const IntegrateSELMChannelStepKernel>().computeFluidKineticEnergy(); });
}

long long SELMChannelIntegrator::getFluidDegreesOfFreedom() const {
    return ChannelGrid(gridSize[0], gridSize[1], gridSize[2], gridSpacing).numDivergenceFreeModes();
}

int SELMChannelIntegrator::getLastExchangeIterations() const {
    requireContext("getLastExchangeIterations");
    return callCore([&] { return kernel.getAs<const IntegrateSELMChannelStepKernel>().getLastExchangeIterations(); });
}

std::map<std::string, double> SELMChannelIntegrator::getStepProfile() const {
    requireContext("getStepProfile");
    std::map<std::string, double> profile = callCore([&] { return kernel.getAs<const IntegrateSELMChannelStepKernel>().getStepProfile(); });
    profile["forces"] = profile["steps"] > 0 ? forceSeconds / profile["steps"] : 0.0;
    return profile;
}

void SELMChannelIntegrator::getStepAveragedVelocities(std::vector<OpenMM::Vec3>& velocities) const {
    requireContext("getStepAveragedVelocities");
    callCore([&] { kernel.getAs<const IntegrateSELMChannelStepKernel>().getStepAveragedVelocities(velocities); });
}

void SELMChannelIntegrator::computeSteadyVelocities(const std::vector<OpenMM::Vec3>& forces, std::vector<OpenMM::Vec3>& velocities) const {
    requireContext("computeSteadyVelocities");
    if ((int) forces.size() != context->getSystem().getNumParticles())
        throw OpenMMException("SELMChannelIntegrator.computeSteadyVelocities: got " + std::to_string(forces.size()) + " forces for " +
                              std::to_string(context->getSystem().getNumParticles()) + " particles");
    callCore([&] { kernel.getAs<const IntegrateSELMChannelStepKernel>().computeSteadyVelocities(*context, forces, velocities); });
}

void SELMChannelIntegrator::createCheckpoint(std::ostream& stream) const {
    callCore([&] { kernel.getAs<const IntegrateSELMChannelStepKernel>().createCheckpoint(*context, stream); });
}

void SELMChannelIntegrator::loadCheckpoint(std::istream& stream) {
    callCore([&] {
        IntegrateSELMChannelStepKernel& stepKernel = kernel.getAs<IntegrateSELMChannelStepKernel>();
        stepKernel.loadCheckpoint(*context, stream);
        // The checkpoint's flow and particle drags (none from an older format) are the state's: the integrator adopts
        // them, as the steps hand the integrator's settings over.
        stepKernel.getFlow(fluidBodyForce, lowerWallVelocity, upperWallVelocity);
        particleDrags.clear();
        const std::vector<double> drags = stepKernel.getParticleDrags();
        for (std::size_t i = 0; i < drags.size(); i++)
            if (drags[i] != 0.0)
                particleDrags[(int) i] = drags[i];
    });
}
