#ifndef CPU_SELM_KERNELS_H_
#define CPU_SELM_KERNELS_H_

#include "ReferenceSELMKernels.h"

namespace SELM {

/**
 * The CPU platform's step: the same numerics core as the Reference kernel, run on the CPU platform's number of
 * threads (its Threads property) with FFTW plans chosen by timing (ChannelTransforms::Planning::Patient) and run
 * on the same threads. Results agree with the Reference kernel to round-off (the random numbers are the same:
 * counter-based); runs with the same seed, number of threads and FFTW plans are bit-identical (plans are timed per
 * process unless the integrator's setDeterministicTransforms(true)). Whether the fluid step runs beside the next
 * step's forces is the integrator's setFluidStepOverlap.
 */
class CpuIntegrateSELMChannelStepKernel : public ReferenceIntegrateSELMChannelStepKernel {
public:
    CpuIntegrateSELMChannelStepKernel(std::string name, const OpenMM::Platform& platform, int threads);
    /**
     * The team's size for this context: the CPU platform's Threads property (OpenMM's default: every core the host
     * shows, or OPENMM_CPU_THREADS), capped at the CPUs the process may use (availableCpus()).
     */
    static int platformThreads(const OpenMM::Platform& platform, OpenMM::ContextImpl& context);
    /** min(requested, cpus), with a one-line warning on stderr when requested is more (once per Context). */
    static int teamThreads(int requested, int cpus);

protected:
    Execution execution(const SELMChannelIntegrator& integrator) const override;

private:
    int threads;
};

} // namespace SELM

#endif
