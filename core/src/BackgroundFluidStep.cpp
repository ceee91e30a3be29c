#include "selm/BackgroundFluidStep.h"
#include "selm/StateChecks.h"

namespace SELM {

namespace {
// Serially there is nothing to overlap with; WhenItPays holds on two-thread teams only (see FluidOverlap).
FluidOverlap fluidOverlapFor(const Execution& e) {
    if (e.threads <= 1 || (e.fluidOverlap == FluidOverlap::WhenItPays && e.threads != 2))
        return FluidOverlap::Never;
    return e.fluidOverlap;
}

void addToRunningAverage(double& average, double sample) { average = (average == 0.0 ? sample : 0.9 * average + 0.1 * sample); }
} // namespace

BackgroundFluidStep::BackgroundFluidStep(const Execution& execution, const Parallel& parallel)
    : parallel_(parallel), overlap_(fluidOverlapFor(execution)) {
    task_.profile = &background_;
}

BackgroundFluidStep::~BackgroundFluidStep() {
    if (running_)
        try {
            parallel_.finishBackground();
        } catch (...) {
        }
}

void BackgroundFluidStep::OverlapTiming::stepStarts() {
    if (lastEndValid)
        addToRunningAverage(betweenSteps, std::chrono::duration<double>(std::chrono::steady_clock::now() - lastEnd).count());
    lastEndValid = false;  // set again once the step has completed
}

void BackgroundFluidStep::OverlapTiming::stepEnds() {
    lastEnd = std::chrono::steady_clock::now();
    lastEndValid = true;
}

void BackgroundFluidStep::OverlapTiming::fluidStepTook(double seconds) { addToRunningAverage(fluidStep, seconds); }

void BackgroundFluidStep::stepStarts() { timing_.stepStarts(); }

void BackgroundFluidStep::stepEnds() { timing_.stepEnds(); }

void BackgroundFluidStep::pause() {
    timing_.lastEndValid = false;
    finish();
}

void BackgroundFluidStep::finish() const {
    if (!running_)
        return;
    running_ = false;
    parallel_.finishBackground();
    StateChecks::fluidFinite(*task_.fluid, task_.step);
}

bool BackgroundFluidStep::overlaps() const {
    return overlap_ == FluidOverlap::Always || (overlap_ == FluidOverlap::WhenItPays && timing_.pays());
}

void BackgroundFluidStep::run(FluidStep& fluidStep, std::uint64_t step, StepProfile& profile, const FaceField& fluid) {
    if (overlaps()) {
        task_.fluidStep = &fluidStep;
        task_.step = step;
        task_.fluid = &fluid;
        parallel_.startBackground(task_);
        running_ = true;
    } else {
        // Timed in turn only (FluidOverlap::WhenItPays): overlapped, it runs narrower and beside the forces.
        const double before = profile.noise + profile.fluid;
        fluidStep.advanceFluid(step, profile);
        timing_.fluidStepTook(profile.noise + profile.fluid - before);
    }
}

} // namespace SELM
