#ifndef SELM_STEP_NOISE_H_
#define SELM_STEP_NOISE_H_

#include "selm/ChannelParameters.h"
#include "selm/FluidScheme.h"
#include "selm/Parallel.h"
#include "selm/RandomStream.h"
#include "selm/ThermalForcing.h"
#include <cstdint>
#include <memory>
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
    enum Stream : std::uint32_t { FluidForcing = 0, ParticleImpulse = 1, SlipParticle = 2, SlipFluid = 3, InitialFluid = 10, DriftDirection = 11 };
    StepNoise(const RandomStream& random, const Parallel& parallel) : random_(random), parallel_(parallel) {}
    /** out <- the normals of the stream at this step, their time added to seconds. */
    void fill(std::uint64_t step, Stream stream, std::vector<double>& out, double& seconds) const;

private:
    const RandomStream& random_;
    const Parallel& parallel_;
};

/**
 * The fluid's thermal forcing of one step (Eq. 46): the generator of the parameters, its normals, and the scale
 * sqrt(2 kT mu / (h^3 dt)) of the fluctuation-dissipation covariance 2 kT mu (-Lf) / (h^3 dt).
 */
class ThermalForcingDraw {
public:
    ThermalForcingDraw(const ChannelParameters& parameters, const ChannelTransforms& transforms, const StepNoise& noise);
    /** The forcing of the given step, its time added to seconds; null at zero temperature. */
    const ForcingRequest* draw(std::uint64_t step, double& seconds);

private:
    const StepNoise& noise_;
    std::unique_ptr<ThermalForcing> generator_;
    std::vector<double> normals_;
    double kT_, scale_;
    ForcingRequest request_{};
};

} // namespace SELM

#endif
