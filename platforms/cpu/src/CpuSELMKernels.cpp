#include "CpuSELMKernels.h"
#include "openmm/Context.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ContextImpl.h"
#include <cstdlib>
#include <string>

using namespace SELM;

namespace {
Execution cpuExecution(int threads) {
    Execution e;
    e.threads = threads;
    // With two or more threads the fluid step of one step runs while OpenMM computes the next step's forces, when
    // these take long enough for it to pay; the results are the same. OPENMM_SELM_OVERLAP_FLUID=0 never overlaps
    // them, =1 always does (benchmarks and tests).
    const char* overlap = std::getenv("OPENMM_SELM_OVERLAP_FLUID");
    const std::string choice = (overlap != nullptr ? overlap : "");
    e.fluidOverlap = (choice == "0" ? FluidOverlap::Never : choice == "1" ? FluidOverlap::Always : FluidOverlap::WhenItPays);
    // Timed (patient) plans are faster, but the planner may pick other algorithms in another process (the last bits of
    // a trajectory then differ); OPENMM_SELM_DETERMINISTIC_FFT=1 keeps the Reference kernel's deterministic plans.
    const char* deterministic = std::getenv("OPENMM_SELM_DETERMINISTIC_FFT");
    e.planning = (deterministic != nullptr && std::string(deterministic) == "1") ? ChannelTransforms::Planning::Deterministic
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
