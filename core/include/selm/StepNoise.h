#ifndef SELM_STEP_NOISE_H_
#define SELM_STEP_NOISE_H_

#include "selm/Parallel.h"
#include "selm/RandomStream.h"
#include <cstdint>
#include <vector>

namespace SELM {

/**
 * The standard normals of a step, by stream. The random numbers are counter-based (step, stream, index): each
 * thread fills its own range, and the numbers depend neither on the number of threads nor on the order in which
 * the streams are drawn.
 */
class StepNoise {
public:
    /** The streams; their numbers are part of what a seed means (trajectories are pinned bit for bit). */
    enum Stream : std::uint32_t { FluidForcing = 0, ParticleImpulse = 1, SlipParticle = 2, SlipFluid = 3, InitialFluid = 10, DriftDirection = 11, InitialVelocities = 12,
                               WallStress = 13 };
    StepNoise(const RandomStream& random, const Parallel& parallel) : random_(random), parallel_(parallel) {}
    /** out <- the normals of the stream at this step, their time added to seconds. */
    void fill(std::uint64_t step, Stream stream, std::vector<double>& out, double& seconds) const;

private:
    const RandomStream& random_;
    const Parallel& parallel_;
};

} // namespace SELM

#endif
