#include "CpuSELMKernels.h"
#include "openmm/Context.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ContextImpl.h"
#include "selm/AvailableCpus.h"
#include <algorithm>
#include <cstdlib>
#include <iostream>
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
    int threads = 1;
    try {
        threads = std::max(1, std::stoi(platform.getPropertyValue(context.getOwner(), "Threads")));
    } catch (const std::exception&) {
    }
    return teamThreads(threads, availableCpus());
}

int CpuIntegrateSELMChannelStepKernel::teamThreads(int requested, int cpus) {
    if (requested <= cpus)
        return requested;
    // The team's members spin between a step's loops; with more of them than CPUs, each hand-off waits for the
    // scheduler to run a member that has no core, and a step takes many times longer than on as many threads as CPUs.
    std::cerr << "SELMChannelIntegrator: the CPU platform's Threads = " << requested << " is more than the " << cpus
              << " CPU(s) this process may use; the integrator runs on " << cpus << " thread(s)" << std::endl;
    return cpus;
}
