#include "CpuSELMKernels.h"
#include "internal/CoreErrors.h"
#include "openmm/Context.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ContextImpl.h"
#include "selm/SchemeNames.h"
#include <string>

using namespace SELM;

CpuIntegrateSELMChannelStepKernel::CpuIntegrateSELMChannelStepKernel(std::string name, const OpenMM::Platform& platform, int threads)
    : ReferenceIntegrateSELMChannelStepKernel(name, platform), threads(threads) {}

Execution CpuIntegrateSELMChannelStepKernel::execution(const SELMChannelIntegrator& integrator) const {
    Execution e;
    e.threads = threads;
    e.fluidOverlap = callCore([&] { return fluidStepOverlaps().parse(integrator.getFluidStepOverlap()); });
    e.planning = integrator.getDeterministicTransforms() ? ChannelTransforms::Planning::Deterministic : ChannelTransforms::Planning::Patient;
    return e;
}

int CpuIntegrateSELMChannelStepKernel::platformThreads(const OpenMM::Platform& platform, OpenMM::ContextImpl& context) {
    try {
        const int threads = std::stoi(platform.getPropertyValue(context.getOwner(), "Threads"));
        return threads > 0 ? threads : 1;
    } catch (const std::exception&) {
        return 1;
    }
}
