#include "CommonSELMKernels.h"
#include "VkFFTTransforms.h"
#include "openmm/KernelFactory.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ContextImpl.h"
#include "openmm/internal/windowsExport.h"
#include "openmm/opencl/OpenCLContext.h"
#include "openmm/opencl/OpenCLPlatform.h"

using namespace SELM;

namespace {
/** The OpenCL platform's part of the GPU step: its context, and VkFFT on its queue for the xy transforms. */
class OpenCLSELMKernelFactory : public OpenMM::KernelFactory {
public:
    OpenMM::KernelImpl* createKernelImpl(std::string name, const OpenMM::Platform& platform, OpenMM::ContextImpl& context) const override {
        if (name != IntegrateSELMChannelStepKernel::Name())
            throw OpenMM::OpenMMException("SELM: the OpenCL kernel factory has no kernel named '" + name + "'");
        OpenMM::OpenCLContext& cl = *static_cast<OpenMM::OpenCLPlatform::PlatformData*>(context.getPlatformData())->contexts[0];
        DeviceXYTransformsFactory transforms = [&cl](OpenMM::ComputeContext&, const ChannelGrid& grid) {
            return std::unique_ptr<DeviceXYTransforms>(new VkFFTTransforms(cl, grid));
        };
        return new CommonIntegrateSELMChannelStepKernel(name, platform, cl, transforms, cl.getDevice().getInfo<CL_DEVICE_NAME>());
    }
};
} // namespace

extern "C" OPENMM_EXPORT void registerPlatforms() {}

/** Registers the kernel on OpenMM's OpenCL platform (present where an OpenCL driver is installed). */
extern "C" OPENMM_EXPORT void registerSELMOpenCLKernelFactories() {
    for (int i = 0; i < OpenMM::Platform::getNumPlatforms(); i++) {
        OpenMM::Platform& platform = OpenMM::Platform::getPlatform(i);
        if (platform.getName() == "OpenCL")
            platform.registerKernelFactory(IntegrateSELMChannelStepKernel::Name(), new OpenCLSELMKernelFactory());
    }
}

// OpenMM's plugin loader looks this up in each library (see the Reference plugin).
extern "C" OPENMM_EXPORT void registerKernelFactories() { registerSELMOpenCLKernelFactories(); }
