#include "CpuSELMKernels.h"
#include "openmm/KernelFactory.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/windowsExport.h"

using namespace SELM;

namespace {
class CpuSELMKernelFactory : public OpenMM::KernelFactory {
public:
    OpenMM::KernelImpl* createKernelImpl(std::string name, const OpenMM::Platform& platform, OpenMM::ContextImpl& context) const override {
        if (name == IntegrateSELMChannelStepKernel::Name())
            return new CpuIntegrateSELMChannelStepKernel(name, platform, CpuIntegrateSELMChannelStepKernel::platformThreads(platform, context));
        throw OpenMM::OpenMMException("SELM: the CPU kernel factory has no kernel named '" + name + "'");
    }
};
} // namespace

extern "C" OPENMM_EXPORT void registerPlatforms() {}

/** Registers the CPU kernel on the CPU platform, replacing the Reference kernel there if that came first. */
extern "C" OPENMM_EXPORT void registerSELMCpuKernelFactories() {
    for (int i = 0; i < OpenMM::Platform::getNumPlatforms(); i++) {
        OpenMM::Platform& platform = OpenMM::Platform::getPlatform(i);
        if (platform.getName() == "CPU")
            platform.registerKernelFactory(IntegrateSELMChannelStepKernel::Name(), new CpuSELMKernelFactory());
    }
}

// OpenMM's plugin loader looks this up in each library (see the Reference plugin).
extern "C" OPENMM_EXPORT void registerKernelFactories() { registerSELMCpuKernelFactories(); }
