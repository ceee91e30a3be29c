#ifndef SELM_COMMON_SELM_KERNELS_H_
#define SELM_COMMON_SELM_KERNELS_H_

#include "ComputeStepBackend.h"
#include "SELMKernels.h"
#include "openmm/common/ComputeContext.h"
#include "selm/ChannelDynamics.h"
#include <memory>

namespace SELM {

/**
 * The step on a GPU platform: the core's step (ChannelDynamics) over the device backend (ComputeStepBackend), on any
 * of OpenMM's common compute platforms; a platform's kernel factory makes it with its context and its xy transforms
 * (as OpenMM's Drude plugin serves OpenCL and CUDA from one common kernel). Every scheme runs on the device in every
 * Precision; the device needs double precision and 64-bit atomics (checkDevice).
 */
class CommonIntegrateSELMChannelStepKernel : public IntegrateSELMChannelStepKernel {
public:
    /** deviceName: for the messages that refuse a device. */
    CommonIntegrateSELMChannelStepKernel(std::string name, const OpenMM::Platform& platform, OpenMM::ComputeContext& context,
                                         DeviceXYTransformsFactory makeTransforms, std::string deviceName);
    ~CommonIntegrateSELMChannelStepKernel() override;
    void initialize(const OpenMM::System& system, const SELMChannelIntegrator& integrator) override;
    void execute(OpenMM::ContextImpl& context, const SELMChannelIntegrator& integrator) override;
    void finishSteps() override { dynamics_->pauseSteps(); }
    double computeKineticEnergy(OpenMM::ContextImpl& context, const SELMChannelIntegrator& integrator) override;
    void getFluidVelocity(std::vector<double>& u, std::vector<double>& v, std::vector<double>& w) const override;
    void setFluidVelocity(const std::vector<double>& u, const std::vector<double>& v, const std::vector<double>& w) override;
    double computeFluidKineticEnergy() const override;
    int getLastExchangeIterations() const override;
    void getStepAveragedVelocities(std::vector<OpenMM::Vec3>& velocities) const override;
    /** steps; step: wall-clock seconds per step (the device runs OpenMM's forces and the step without a pause between them); synchronisations: the step's waits for the device per step. */
    std::map<std::string, double> getStepProfile() const override;
    void computeSteadyVelocities(OpenMM::ContextImpl& context, const std::vector<OpenMM::Vec3>& forces, std::vector<OpenMM::Vec3>& velocities) const override;
    void getWallShearStress(OpenMM::Vec3& lower, OpenMM::Vec3& upper) const override;
    void getFlow(OpenMM::Vec3& bodyForce, OpenMM::Vec3& lowerWall, OpenMM::Vec3& upperWall) const override;
    void createCheckpoint(OpenMM::ContextImpl& context, std::ostream& stream) const override;
    void loadCheckpoint(OpenMM::ContextImpl& context, std::istream& stream) override;
    std::vector<double> getParticleDrags() const override { return dynamics_->parameters().particleDrags; }

    /**
     * Throws, naming the device and what it lacks, unless it has double precision and 64-bit global atomics, which
     * the device backend needs in every Precision (precision: the one asked for, for the message).
     */
    static void checkDevice(const std::string& deviceName, bool doublePrecision, bool longAtomics, const std::string& precision);

private:
    OpenMM::ComputeContext& cc_;
    DeviceXYTransformsFactory makeTransforms_;
    std::string deviceName_;
    std::unique_ptr<ChannelDynamics> dynamics_;  // mutable state behind const queries
    ComputeStepBackend* backend_ = nullptr;      // dynamics_' backend
    double stepSeconds_ = 0.0;
    std::uint64_t profiledSteps_ = 0;
};

} // namespace SELM

#endif
