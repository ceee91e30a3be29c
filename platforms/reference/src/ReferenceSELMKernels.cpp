#include "ReferenceSELMKernels.h"
#include "ReferencePlatform.h"
#include "internal/ChannelParametersFromIntegrator.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ContextImpl.h"
#include "openmm/internal/OSRngSeed.h"
#include <cmath>
#include <new>
#include <sstream>

using namespace SELM;
using OpenMM::ContextImpl;
using OpenMM::OpenMMException;
using OpenMM::Vec3;

namespace {
OpenMM::ReferencePlatform::PlatformData& platformData(ContextImpl& context) {
    return *static_cast<OpenMM::ReferencePlatform::PlatformData*>(context.getPlatformData());
}
} // namespace

void SELM::checkBoxMatchesGrid(const Vec3* box, const ChannelGrid& g) {
    const double tol = 1e-6;
    auto mismatch = [&](double value, double expected) { return std::abs(value - expected) > tol * expected; };
    std::ostringstream m;
    m << "SELMChannelIntegrator: the periodic box (" << box[0] << ", " << box[1] << ", " << box[2] << ") nm does not match the grid: ";
    if (box[0][1] != 0 || box[0][2] != 0 || box[1][0] != 0 || box[1][2] != 0 || box[2][0] != 0 || box[2][1] != 0) {
        m << "the box must be rectangular";
        throw OpenMMException(m.str());
    }
    if (mismatch(box[0][0], g.lengthX()) || mismatch(box[1][1], g.lengthY())) {
        m << "its x and y sides must equal Nx*h = " << g.lengthX() << " nm and Ny*h = " << g.lengthY() << " nm";
        throw OpenMMException(m.str());
    }
    if (box[2][2] < g.lengthZ() * (1 - tol)) {
        m << "its z side must be at least the channel height Nz*h = " << g.lengthZ() << " nm";
        throw OpenMMException(m.str());
    }
}

void ReferenceIntegrateSELMChannelStepKernel::initialize(const OpenMM::System& system, const SELMChannelIntegrator& integrator) {
    if (system.getNumConstraints() > 0)
        throw OpenMMException("SELMChannelIntegrator: the System has " + std::to_string(system.getNumConstraints()) +
                              " constraints; constraints are not supported (use a stiff HarmonicBondForce instead)");
    std::vector<double> masses(system.getNumParticles());
    for (int i = 0; i < system.getNumParticles(); i++) {
        if (system.isVirtualSite(i))
            throw OpenMMException("SELMChannelIntegrator: particle " + std::to_string(i) + " is a virtual site; virtual sites are not supported");
        masses[i] = system.getParticleMass(i);
    }
    const ChannelParameters params = channelParameters(integrator);
    Vec3 box[3];
    system.getDefaultPeriodicBoxVectors(box[0], box[1], box[2]);
    checkBoxMatchesGrid(box, params.grid);
    const int seed = (integrator.getRandomNumberSeed() == 0 ? osrngseed() : integrator.getRandomNumberSeed());
    const Execution e = execution(integrator);
    try {
        dynamics = std::make_unique<HostChannelDynamics>(params, masses, (std::uint64_t) (std::uint32_t) seed, e);
        numParticles = system.getNumParticles();
    } catch (const std::bad_alloc&) {
        // The estimate ChannelDynamics checks first was within the limit, but the memory was not there (other processes).
        std::ostringstream m;
        m << "SELMChannelIntegrator: out of memory creating the Context for gridSize = (" << params.grid.nx << ", " << params.grid.ny << ", "
          << params.grid.nz << "), estimated " << ParameterChecks::estimatedBytes(params.grid) / 1e9 << " GB; use a smaller grid or free memory";
        throw OpenMMException(m.str());
    }
}

void ReferenceIntegrateSELMChannelStepKernel::bind(ContextImpl& context) const {
    OpenMM::ReferencePlatform::PlatformData& data = platformData(context);
    dynamics->bind(*data.positions, *data.velocities, *data.forces);
}

void ReferenceIntegrateSELMChannelStepKernel::execute(ContextImpl& context, const SELMChannelIntegrator& integrator) {
    OpenMM::ReferencePlatform::PlatformData& data = platformData(context);
    bind(context);
    dynamics->setParameters(channelParameters(integrator));
    checkBoxMatchesGrid(data.periodicBoxVectors, dynamics->parameters().grid);
    dynamics->step();
    data.time += integrator.getStepSize();
    data.stepCount++;
}

double ReferenceIntegrateSELMChannelStepKernel::computeKineticEnergy(ContextImpl& context, const SELMChannelIntegrator& integrator) {
    bind(context);
    return dynamics->particleKineticEnergy();
}

void ReferenceIntegrateSELMChannelStepKernel::getFluidVelocity(std::vector<double>& u, std::vector<double>& v, std::vector<double>& w) const {
    toComponents(dynamics->fluidVelocity(), u, v, w);
}

void ReferenceIntegrateSELMChannelStepKernel::setFluidVelocity(const std::vector<double>& u, const std::vector<double>& v, const std::vector<double>& w) {
    dynamics->setFluidVelocity(fromComponents(u, v, w));
}

double ReferenceIntegrateSELMChannelStepKernel::computeFluidKineticEnergy() const { return dynamics->fluidKineticEnergy(); }

int ReferenceIntegrateSELMChannelStepKernel::getLastExchangeIterations() const { return dynamics->lastExchangeIterations(); }

std::map<std::string, double> ReferenceIntegrateSELMChannelStepKernel::getStepProfile() const {
    const StepProfile p = dynamics->profile();
    const double steps = (double) p.steps, perStep = (p.steps > 0 ? 1.0 / steps : 0.0);
    const ChannelTransforms& transforms = dynamics->host().transforms();
    const auto seconds = transforms.timePerExecution();
    double lowerBound = 0.0;
    for (int k = 0; k < ChannelTransforms::NumKinds; k++)
        lowerBound += seconds[k] * transforms.executionCounts()[k];
    return {{"steps", steps}, {"step", p.total * perStep}, {"noise", p.noise * perStep}, {"exchange", p.exchange * perStep},
            {"fluid", p.fluid * perStep}, {"coupling", p.coupling * perStep}, {"overlapped", p.overlapped * perStep},
            {"transforms", lowerBound * perStep}, {"threads", (double) dynamics->host().threads()}};
}

void ReferenceIntegrateSELMChannelStepKernel::getStepAveragedVelocities(std::vector<Vec3>& velocities) const {
    dynamics->stepAveragedVelocities(velocities);
    velocities.resize(numParticles);
}

void ReferenceIntegrateSELMChannelStepKernel::computeSteadyVelocities(ContextImpl& context, const std::vector<Vec3>& forces,
                                                                      std::vector<Vec3>& velocities) const {
    bind(context);
    dynamics->steadyVelocities(forces, velocities);
}

void ReferenceIntegrateSELMChannelStepKernel::getWallShearStress(Vec3& lower, Vec3& upper) const { dynamics->wallShearStress(lower, upper); }

void ReferenceIntegrateSELMChannelStepKernel::getFlow(Vec3& bodyForce, Vec3& lowerWall, Vec3& upperWall) const {
    flowSettings(dynamics->parameters().flow, bodyForce, lowerWall, upperWall);
}

void ReferenceIntegrateSELMChannelStepKernel::createCheckpoint(ContextImpl& context, std::ostream& stream) const { dynamics->writeCheckpoint(stream); }

void ReferenceIntegrateSELMChannelStepKernel::loadCheckpoint(ContextImpl& context, std::istream& stream) {
    dynamics->readCheckpoint(stream);
}
