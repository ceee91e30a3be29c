#ifndef OPENCL_SELM_KERNELS_H_
#define OPENCL_SELM_KERNELS_H_

#include "SELMKernels.h"
#include "selm/ChannelDynamics.h"
#include "openmm/opencl/OpenCLArray.h"
#include "openmm/opencl/OpenCLContext.h"
#include <chrono>
#include <memory>

namespace SELM {

class DeviceXYTransforms;

/**
 * The OpenCL platform's step, on the device: positions, velocities and forces stay in OpenMM's device arrays,
 * the fluid, its mode factors, the kernel stencils and the random numbers live in device memory, and a step
 * copies no particle or fluid data between host and device (it reads back the exchange's residual norms and one
 * error word). It runs the default method: fluid scheme 'crank-nicolson', exchange scheme 'midpoint', kernel
 * 'peskin4', thermal forcing 'spectral', in every OpenMM Precision (single, mixed, double): OpenMM's posq and velm
 * are read and written in their precision (posq + posqCorrection in mixed), while the fluid, the exchange and the
 * coupling stay double precision (the device needs cl_khr_fp64); anything else is refused with an error that says
 * so. The same numerics as the core (ChannelDynamics), whose host classes make the factors, the initial fluid, the
 * checkpoints and the steady probe; the random numbers are the core's counter-based streams, so a trajectory
 * matches the Reference kernel's with the same seed to round-off (to float round-off in mixed and single).
 */
class OpenCLIntegrateSELMChannelStepKernel : public IntegrateSELMChannelStepKernel {
public:
    OpenCLIntegrateSELMChannelStepKernel(std::string name, const OpenMM::Platform& platform, OpenMM::OpenCLContext& cl);
    ~OpenCLIntegrateSELMChannelStepKernel() override;
    void initialize(const OpenMM::System& system, const SELMChannelIntegrator& integrator) override;
    void execute(OpenMM::ContextImpl& context, const SELMChannelIntegrator& integrator) override;
    void finishSteps() override {}
    double computeKineticEnergy(OpenMM::ContextImpl& context, const SELMChannelIntegrator& integrator) override;
    void getFluidVelocity(std::vector<double>& u, std::vector<double>& v, std::vector<double>& w) const override;
    void setFluidVelocity(const std::vector<double>& u, const std::vector<double>& v, const std::vector<double>& w) override;
    double computeFluidKineticEnergy() const override;
    int getLastExchangeIterations() const override { return lastIterations_; }
    void getStepAveragedVelocities(std::vector<OpenMM::Vec3>& velocities) const override;
    /** steps, and step: wall-clock seconds per step (the device runs OpenMM's forces and the step without a pause between them). */
    std::map<std::string, double> getStepProfile() const override;
    void computeSteadyVelocities(OpenMM::ContextImpl& context, const std::vector<OpenMM::Vec3>& forces, std::vector<OpenMM::Vec3>& velocities) const override;
    void createCheckpoint(OpenMM::ContextImpl& context, std::ostream& stream) const override;
    void loadCheckpoint(OpenMM::ContextImpl& context, std::istream& stream) override;

    /** Throws, naming what the OpenCL kernel lacks and what it supports, unless it runs these parameters. */
    static void checkSupported(const ChannelParameters& parameters);
    /**
     * Throws, naming the device and what it lacks, unless it has double precision (cl_khr_fp64) and 64-bit global
     * atomics (cl_khr_int64_base_atomics), which the kernel needs in every Precision (precision: the one asked for,
     * for the message).
     */
    static void checkDevice(const std::string& deviceName, bool doublePrecision, bool longAtomics, const std::string& precision);

private:
    /** A face field on the device: u, v, w, each a stack of z planes (coupling.cl). */
    struct DeviceField {
        OpenMM::OpenCLArray comp[3];
    };
    struct Kernels;
    struct ExchangeSpace;  // the exchange's conjugate-gradient vectors and passes on the device (ConjugateGradients.h)
    void configure(const ChannelParameters& p);
    void initializeField(DeviceField& f, const std::string& name);
    void uploadFluid(const FaceField& f);
    FaceField downloadFluid() const;
    void fillNormals(std::uint32_t stream, int count, OpenMM::OpenCLArray& out);
    void interpolate(DeviceField& f, OpenMM::OpenCLArray& out);
    /** out = Lambda q (overwrite) or out += Lambda q. */
    void spread(OpenMM::OpenCLArray& q, DeviceField& out, bool overwrite);
    void project(DeviceField& f);
    /** Sums the two columns of terms_ on the device and reads them back. */
    void sumTerms(double sums[2]);
    void midpointExchange();
    void fluidStep();
    void throwIfFlagged();

    OpenMM::OpenCLContext& cl_;
    ChannelParameters params_;
    std::unique_ptr<ChannelDynamics> host_;  // the core on the host: initial fluid, projection of a set fluid, checkpoints, steady probe
    std::unique_ptr<DeviceXYTransforms> transforms_;
    std::unique_ptr<Kernels> kernels_;
    std::uint64_t seed_ = 0, stepCount_ = 0;
    int numAtoms_ = 0, numCoupled_ = 0, lastIterations_ = 0;
    std::vector<double> masses_;
    DeviceField fluid_, share_, directionShare_;
    OpenMM::OpenCLArray spectrum_[3], pressure_, pressureSpectrum_, accumulator_, spreadScale_;
    OpenMM::OpenCLArray kappa2_, symbolA_, symbolB_, horizontalFactors_, verticalFactors_, pressureFactors_;
    OpenMM::OpenCLArray amplitude_[3], synthesis_[3], normalLayout_, zigguratEdges_, zigguratRatios_;
    OpenMM::OpenCLArray fluidNormals_, particleNormals_, coupledRank_;
    OpenMM::OpenCLArray stencilIndex_, stencilWeight_, stencilCount_, squaredWeightSums_;
    OpenMM::OpenCLArray midpoint_, velocity_, averaged_, interpolated_, rhs_, diagonal_, residual_, precond_, direction_, solution_, product_;
    OpenMM::OpenCLArray terms_, sums_, flags_;
    double stepSeconds_ = 0.0;
    std::uint64_t profiledSteps_ = 0;
};

} // namespace SELM

#endif
