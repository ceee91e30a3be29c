#ifndef SELM_EXECUTION_H_
#define SELM_EXECUTION_H_

#include "selm/ChannelTransforms.h"

namespace SELM {

/**
 * Whether step() leaves its fluid step running on a member of the team when it returns, so that it overlaps with
 * OpenMM's forces of the next step (the positions do not depend on it; the results are bit-identical either way).
 */
enum class FluidOverlap {
    Never,
    /**
     * On a team of two threads, when the time between steps (OpenMM's forces), averaged over the last steps, is
     * at least a quarter of the fluid step's run in turn: below that, the hand-overs and the stretches the
     * background member runs alone cost more than the overlap saves (BenchCore's FluidOnlyStepOverlapped against
     * FluidOnlyStep, bench/results/design_choices.md). With more threads the overlapped fluid step runs on two of
     * them only (Parallel::startBackground), which costs more than the overlap can save unless the forces take
     * much longer.
     */
    WhenItPays,
    Always
};

/** How a platform kernel runs the core: threads, and how FFTW plans are chosen. */
struct Execution {
    int threads = 1;                                                                     ///< 1: serial (the Reference kernel)
    ChannelTransforms::Planning planning = ChannelTransforms::Planning::Deterministic;  ///< Measured, Patient: faster plans, chosen by timing
    FluidOverlap fluidOverlap = FluidOverlap::Never;  ///< with more than one thread
};

} // namespace SELM

#endif
