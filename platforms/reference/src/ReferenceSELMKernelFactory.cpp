#include "ReferenceSELMKernels.h"
#include "ReferencePlatform.h"
#include "openmm/KernelFactory.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/windowsExport.h"

using namespace SELM;

namespace {
class ReferenceSELMKernelFactory : public OpenMM::KernelFactory {
public:
    OpenMM::KernelImpl* createKernelImpl(std::string name, const OpenMM::Platform& platform, OpenMM::ContextImpl& context) const override {
        if (name == IntegrateSELMChannelStepKernel::Name())
            return new ReferenceIntegrateSELMChannelStepKernel(name, platform);
        throw OpenMM::OpenMMException("SELM: the Reference kernel factory has no kernel named '" + name + "'");
    }
};
} // namespace

extern "C" OPENMM_EXPORT void registerPlatforms() {}

/**
 * Registers the Reference kernel on every platform derived from the Reference platform (the CPU platform
 * is one), one factory object per platform. Loaded plugins are registered in load order, so the default
 * plugins (CPU) must be loaded first.
 */
extern "C" OPENMM_EXPORT void registerKernelFactories() {
    for (int i = 0; i < OpenMM::Platform::getNumPlatforms(); i++) {
        OpenMM::Platform& platform = OpenMM::Platform::getPlatform(i);
        if (dynamic_cast<OpenMM::ReferencePlatform*>(&platform) != nullptr && !platform.supportsKernels({IntegrateSELMChannelStepKernel::Name()}))
            platform.registerKernelFactory(IntegrateSELMChannelStepKernel::Name(), new ReferenceSELMKernelFactory());
    }
}

extern "C" OPENMM_EXPORT void registerSELMReferenceKernelFactories() { registerKernelFactories(); }
