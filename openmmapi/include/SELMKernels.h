#ifndef OPENMM_SELM_KERNELS_H_
#define OPENMM_SELM_KERNELS_H_

#include "SELMChannelIntegrator.h"
#include "openmm/KernelImpl.h"
#include "openmm/System.h"
#include <iosfwd>
#include <map>
#include <string>
#include <vector>

namespace SELM {

/** Advances a System with SELMChannelIntegrator by one step; owns the fluid and the random state. */
class IntegrateSELMChannelStepKernel : public OpenMM::KernelImpl {
public:
    static std::string Name() { return "IntegrateSELMChannelStep"; }
    IntegrateSELMChannelStepKernel(std::string name, const OpenMM::Platform& platform) : KernelImpl(name, platform) {}
    virtual void initialize(const OpenMM::System& system, const SELMChannelIntegrator& integrator) = 0;
    /** One step; the forces at the current positions have been computed. */
    virtual void execute(OpenMM::ContextImpl& context, const SELMChannelIntegrator& integrator) = 0;
    /**
     * Completes what execute() left running (the CPU kernel's fluid step, overlapped with the forces of the next
     * step); the integrator calls it when its steps are done, so that nothing runs between calls to step().
     */
    virtual void finishSteps() = 0;
    virtual double computeKineticEnergy(OpenMM::ContextImpl& context, const SELMChannelIntegrator& integrator) = 0;
    virtual void getFluidVelocity(std::vector<double>& u, std::vector<double>& v, std::vector<double>& w) const = 0;
    virtual void setFluidVelocity(const std::vector<double>& u, const std::vector<double>& v, const std::vector<double>& w) = 0;
    virtual double computeFluidKineticEnergy() const = 0;
    virtual int getLastExchangeIterations() const = 0;
    /** Seconds per step by phase, and the summed time of the step's FFTW transforms (see SELMChannelIntegrator). */
    virtual std::map<std::string, double> getStepProfile() const = 0;
    /** (X^{n+1} - X^n)/dt of the last step for every particle. */
    virtual void getStepAveragedVelocities(std::vector<OpenMM::Vec3>& velocities) const = 0;
    /** The steady velocities for the given forces at the current positions (see SELMChannelIntegrator). */
    virtual void computeSteadyVelocities(OpenMM::ContextImpl& context, const std::vector<OpenMM::Vec3>& forces,
                                         std::vector<OpenMM::Vec3>& velocities) const = 0;
    /** The wall shear stress of the last step (see SELMChannelIntegrator). */
    virtual void getWallShearStress(OpenMM::Vec3& lower, OpenMM::Vec3& upper) const = 0;
    /** The flow the dynamics runs with (after loadCheckpoint: the checkpoint's), as the integrator's settings. */
    virtual void getFlow(OpenMM::Vec3& bodyForce, OpenMM::Vec3& lowerWall, OpenMM::Vec3& upperWall) const = 0;
    virtual void createCheckpoint(OpenMM::ContextImpl& context, std::ostream& stream) const = 0;
    virtual void loadCheckpoint(OpenMM::ContextImpl& context, std::istream& stream) = 0;
    /** The particles' own drags the step uses (by index, 0: the integrator's drag): after loadCheckpoint, the checkpoint's. */
    virtual std::vector<double> getParticleDrags() const = 0;
};

} // namespace SELM

#endif
