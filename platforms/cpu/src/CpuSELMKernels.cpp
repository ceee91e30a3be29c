#include "CpuSELMKernels.h"
#include "openmm/Context.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ContextImpl.h"
#include <string>

using namespace SELM;

namespace {
Execution cpuExecution(int threads) {
    Execution e;
    e.threads = threads;
    e.planning = ChannelTransforms::Planning::Measured;
    return e;
}
} // namespace

CpuIntegrateSELMChannelStepKernel::CpuIntegrateSELMChannelStepKernel(std::string name, const OpenMM::Platform& platform, int threads)
    : ReferenceIntegrateSELMChannelStepKernel(name, platform, cpuExecution(threads)) {}

int CpuIntegrateSELMChannelStepKernel::platformThreads(const OpenMM::Platform& platform, OpenMM::ContextImpl& context) {
    try {
        const int threads = std::stoi(platform.getPropertyValue(context.getOwner(), "Threads"));
        return threads > 0 ? threads : 1;
    } catch (const std::exception&) {
        return 1;
    }
}
