#include "CpuSELMKernels.h"
#include "openmm/Context.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ContextImpl.h"
#include <cstdlib>
#include <string>

using namespace SELM;

namespace {
std::string environment(const char* name) {
    const char* value = std::getenv(name);
    return value != nullptr ? value : "";
}

Execution cpuExecution(int threads) {
    Execution e;
    e.threads = threads;
    // On two threads the fluid step of one step runs while OpenMM computes the next step's forces, when these take
    // long enough for it to pay; the results are the same. OPENMM_SELM_OVERLAP_FLUID=0 never overlaps them, =1
    // always does (benchmarks and tests).
    const std::string overlap = environment("OPENMM_SELM_OVERLAP_FLUID");
    e.fluidOverlap = (overlap == "0" ? FluidOverlap::Never : overlap == "1" ? FluidOverlap::Always : FluidOverlap::WhenItPays);
    // Timed (patient) plans are faster, but the planner may pick other algorithms in another process (the last bits of
    // a trajectory then differ); OPENMM_SELM_DETERMINISTIC_FFT=1 keeps the Reference kernel's deterministic plans.
    e.planning = (environment("OPENMM_SELM_DETERMINISTIC_FFT") == "1") ? ChannelTransforms::Planning::Deterministic
                                                                       : ChannelTransforms::Planning::Patient;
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
