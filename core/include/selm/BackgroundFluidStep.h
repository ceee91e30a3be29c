#ifndef SELM_BACKGROUND_FLUID_STEP_H_
#define SELM_BACKGROUND_FLUID_STEP_H_

#include "selm/Execution.h"
#include "selm/GridFields.h"
#include "selm/Parallel.h"
#include "selm/StepBackend.h"
#include "selm/StepProfile.h"
#include <chrono>
#include <cstdint>

namespace SELM {

/**
 * Runs the fluid step of the inertial schemes either in turn or left running on a member of the team when the step
 * returns, beside OpenMM's forces of the next step (Execution::fluidOverlap); the positions do not depend on it,
 * and the results are bit-identical either way. It owns the decision (FluidOverlap::WhenItPays times the steps)
 * and the wait: whatever reads or changes the fluid, or what the fluid step uses, calls finish() first.
 */
class BackgroundFluidStep {
public:
    /** The fluid step itself: the fluid over dt with the thermal forcing of the given step, its times into profile. */
    using FluidStep = StepBackend::FluidStep;

    BackgroundFluidStep(const Execution& execution, const Parallel& parallel);
    /** Waits for a fluid step still running (what it threw no longer matters). */
    ~BackgroundFluidStep();
    BackgroundFluidStep(const BackgroundFluidStep&) = delete;
    BackgroundFluidStep& operator=(const BackgroundFluidStep&) = delete;

    /** A step starts: the time since the last one ended was OpenMM's forces. */
    void stepStarts();
    void stepEnds();
    /** The caller stops stepping for now (the end of Integrator::step): waits, and the time until the next step is not the forces'. */
    void pause();

    /**
     * The fluid step of the given step, which advances `fluid`: left running in the background when the overlap pays
     * (its times then go to background(), and `fluid` is checked finite when it is waited for), otherwise run now
     * with its times in profile.
     */
    void run(FluidStep& fluidStep, std::uint64_t step, StepProfile& profile, const FaceField& fluid);
    /** Waits for a fluid step left running and checks that its result is finite. */
    void finish() const;
    bool running() const { return running_; }
    /** The noise and fluid times of the fluid steps run in the background. */
    const StepProfile& background() const { return background_; }

private:
    bool overlaps() const;

    const Parallel& parallel_;
    FluidOverlap overlap_;
    // What FluidOverlap::WhenItPays decides by: running averages (seconds) of the time between steps (OpenMM's
    // forces; not across pauses) and of the fluid step run in turn.
    struct OverlapTiming {
        void stepStarts();
        void stepEnds();
        void fluidStepTook(double seconds);
        bool pays() const { return fluidStep > 0.0 && betweenSteps >= 0.25 * fluidStep; }
        double betweenSteps = 0.0, fluidStep = 0.0;
        std::chrono::steady_clock::time_point lastEnd;
        bool lastEndValid = false;
    } timing_;
    StepProfile background_;
    // The fluid step left running: waiting for it changes no state that a caller can see.
    struct Task : Parallel::Task {
        void execute(int) override { fluidStep->advanceFluid(step, *profile); }
        FluidStep* fluidStep = nullptr;
        StepProfile* profile = nullptr;
        const FaceField* fluid = nullptr;
        std::uint64_t step = 0;
    } task_;
    mutable bool running_ = false;
};

} // namespace SELM

#endif
