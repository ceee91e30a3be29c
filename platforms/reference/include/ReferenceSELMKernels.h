#ifndef REFERENCE_SELM_KERNELS_H_
#define REFERENCE_SELM_KERNELS_H_

#include "SELMKernels.h"
#include "selm/Execution.h"
#include "selm/HostChannelDynamics.h"
#include <memory>

namespace SELM {

/**
 * The Reference platform's step: the core's step on the host backend (HostChannelDynamics), bound to the platform
 * data's positions, velocities and forces. Registered on every platform derived from Reference (CPU
 * included) until a platform has a kernel of its own.
 */
class ReferenceIntegrateSELMChannelStepKernel : public IntegrateSELMChannelStepKernel {
public:
    ReferenceIntegrateSELMChannelStepKernel(std::string name, const OpenMM::Platform& platform) : IntegrateSELMChannelStepKernel(name, platform) {}
    void initialize(const OpenMM::System& system, const SELMChannelIntegrator& integrator) override;
    void execute(OpenMM::ContextImpl& context, const SELMChannelIntegrator& integrator) override;
    void finishSteps() override { dynamics->pauseSteps(); }
    double computeKineticEnergy(OpenMM::ContextImpl& context, const SELMChannelIntegrator& integrator) override;
    void getFluidVelocity(std::vector<double>& u, std::vector<double>& v, std::vector<double>& w) const override;
    void setFluidVelocity(const std::vector<double>& u, const std::vector<double>& v, const std::vector<double>& w) override;
    double computeFluidKineticEnergy() const override;
    int getLastExchangeIterations() const override;
    void getStepAveragedVelocities(std::vector<OpenMM::Vec3>& velocities) const override;
    std::map<std::string, double> getStepProfile() const override;
    void computeSteadyVelocities(OpenMM::ContextImpl& context, const std::vector<OpenMM::Vec3>& forces, std::vector<OpenMM::Vec3>& velocities) const override;
    void getWallShearStress(OpenMM::Vec3& lower, OpenMM::Vec3& upper) const override;
    void getFlow(OpenMM::Vec3& bodyForce, OpenMM::Vec3& lowerWall, OpenMM::Vec3& upperWall) const override;
    void createCheckpoint(OpenMM::ContextImpl& context, std::ostream& stream) const override;
    void loadCheckpoint(OpenMM::ContextImpl& context, std::istream& stream) override;
    std::vector<double> getParticleDrags() const override { return dynamics->parameters().particleDrags; }

protected:
    /** How this platform runs the core for the integrator's settings: serially with deterministic FFTW plans here. */
    virtual Execution execution(const SELMChannelIntegrator& integrator) const { return Execution(); }

private:
    /** The backend bound to the context's particle arrays (they live as long as the context). */
    void bind(OpenMM::ContextImpl& context) const;
    std::unique_ptr<HostChannelDynamics> dynamics;  // mutable state behind const queries (the probe reuses its scratch)
    int numParticles = 0;
};

/** Checks that the periodic box is Nx*h by Ny*h in x and y, rectangular, and at least Nz*h tall. */
void checkBoxMatchesGrid(const OpenMM::Vec3* box, const ChannelGrid& grid);

} // namespace SELM

#endif
