#include "CpuSELMKernels.h"
#include "internal/CoreErrors.h"
#include "openmm/Context.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ContextImpl.h"
#include "selm/AvailableCpus.h"
#include "selm/SchemeNames.h"
#include <algorithm>
#include <iostream>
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
