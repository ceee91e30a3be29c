#ifndef SELM_STEP_PROFILE_H_
#define SELM_STEP_PROFILE_H_

#include <chrono>
#include <cstdint>

namespace SELM {

/** Adds the wall-clock time of a scope to a counter (a few nanoseconds per use). */
class Stopwatch {
public:
    explicit Stopwatch(double& total) : total_(total), start_(std::chrono::steady_clock::now()) {}
    ~Stopwatch() { total_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }

private:
    double& total_;
    std::chrono::steady_clock::time_point start_;
};

/** Where the time of the steps so far went (seconds, summed over steps). */
struct StepProfile {
    std::uint64_t steps = 0;
    double total = 0;     ///< the whole step, OpenMM's forces excluded
    double noise = 0;     ///< random numbers
    double exchange = 0;  ///< the drag exchange (including its share of coupling and projections)
    double fluid = 0;     ///< the fluid step (with its thermal forcing generated in it)
    double coupling = 0;  ///< kernel weights, interpolation and spreading (inside the exchange and the steady solves)
    double overlapped = 0;  ///< the part of noise and fluid run in the background, beside OpenMM's forces (in total only while the next step waits for it)
};

} // namespace SELM

#endif
