#ifndef SELM_STABILITY_LIMITS_H_
#define SELM_STABILITY_LIMITS_H_

#include "selm/ChannelParameters.h"
#include "selm/CoupledParticles.h"
#include "selm/PressureProjection.h"
#include "selm/StepBackend.h"

namespace SELM {

/**
 * The conditionally stable schemes' limits, refused with an Error that names the largest stable step: the
 * Euler-Maruyama fluid (nu dt/h^2 <= 1/6) and the explicit exchange (lambda_max(X W) < 2, X = diag(drag_i dt); drag dt
 * lambda_max(W) < 2 for equal drags).
 */
namespace StabilityLimits {

/**
 * What can be refused before any configuration is known: the Euler-Maruyama fluid's limit, and the explicit
 * exchange when even one isolated particle (the lightest, for equal drags) is past its limit (then every
 * configuration is).
 */
void checkSchemes(const ChannelParameters& parameters, const CoupledParticles& particles, StepBackend& backend);

/**
 * The smallest, over positions in a cell mid-channel, of lambda_max(W) for one isolated particle of the given
 * inverse mass: by interlacing, a lower bound of lambda_max(W) for every configuration (it only grows near the
 * walls). The host computation behind StepBackend::isolatedParticleSlipEigenvalue.
 */
double isolatedParticleSlipEigenvalue(const ChannelParameters& parameters, PressureProjection& projection, double inverseMass);

/**
 * The explicit exchange's limit lambda_max(X W) < 2 for the configuration the backend's kernels are located at: by
 * Lanczos on x S W S (DragExchange.h), on W itself for equal drags.
 */
void checkExplicitExchange(const ChannelParameters& parameters, const CoupledParticles& particles, StepBackend& backend);

} // namespace StabilityLimits

} // namespace SELM

#endif
