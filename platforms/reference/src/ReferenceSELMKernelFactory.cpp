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
 * Registers the Reference kernel on every platform derived from the Reference platform that has no SELM
 * kernel yet, one factory object per platform. The CPU plugin replaces it on the CPU platform whatever the
 * order of registration. OpenMM's own plugins (CPU) must be loaded first.
 */
extern "C" OPENMM_EXPORT void registerSELMReferenceKernelFactories() {
    for (int i = 0; i < OpenMM::Platform::getNumPlatforms(); i++) {
        OpenMM::Platform& platform = OpenMM::Platform::getPlatform(i);
        if (dynamic_cast<OpenMM::ReferencePlatform*>(&platform) != nullptr && !platform.supportsKernels({IntegrateSELMChannelStepKernel::Name()}))
            platform.registerKernelFactory(IntegrateSELMChannelStepKernel::Name(), new ReferenceSELMKernelFactory());
    }
}

// The entry point OpenMM's plugin loader looks up in each library; the work is done under a unique name, as
// several SELM plugins linked into one program would otherwise resolve to one registerKernelFactories.
extern "C" OPENMM_EXPORT void registerKernelFactories() { registerSELMReferenceKernelFactories(); }
