#ifndef SELM_STABILITY_LIMITS_H_
#define SELM_STABILITY_LIMITS_H_

#include "selm/ChannelParameters.h"
#include "selm/CoupledParticles.h"
#include "selm/PressureProjection.h"
#include "selm/StepBackend.h"

namespace SELM {

/**
 * The conditionally stable schemes' limits, refused with an Error that names the largest stable step: the
 * Euler-Maruyama fluid (nu dt/h^2 <= 1/6) and the explicit exchange (drag dt lambda_max(W) < 2).
 */
namespace StabilityLimits {

/**
 * What can be refused before any configuration is known: the Euler-Maruyama fluid's limit, and the explicit
 * exchange when even one isolated particle of the smallest mass is past its limit (then every configuration is).
 */
void checkSchemes(const ChannelParameters& parameters, const CoupledParticles& particles, StepBackend& backend);

/**
 * The smallest, over positions in a cell mid-channel, of lambda_max(W) for one isolated particle of the given
 * inverse mass: by interlacing, a lower bound of lambda_max(W) for every configuration (it only grows near the
 * walls). The host computation behind StepBackend::isolatedParticleSlipEigenvalue.
 */
double isolatedParticleSlipEigenvalue(const ChannelParameters& parameters, PressureProjection& projection, double inverseMass);

/** The explicit exchange's limit drag dt lambda_max(W) < 2 for the configuration the backend's kernels are located at. */
void checkExplicitExchange(const ChannelParameters& parameters, StepBackend& backend, std::size_t numCoupled);

} // namespace StabilityLimits

} // namespace SELM

#endif
