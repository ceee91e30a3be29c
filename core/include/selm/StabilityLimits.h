#ifndef SELM_STABILITY_LIMITS_H_
#define SELM_STABILITY_LIMITS_H_

#include "selm/ChannelParameters.h"
#include "selm/CoupledParticles.h"
#include "selm/KernelCoupling.h"
#include "selm/PressureProjection.h"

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
void checkSchemes(const ChannelParameters& parameters, const CoupledParticles& particles, const PressureProjection& projection);

/** The explicit exchange's limit drag dt lambda_max(W) < 2 for the configuration the coupling is located at. */
void checkExplicitExchange(const ChannelParameters& parameters, const KernelCoupling& coupling, PressureProjection& projection,
                           const std::vector<double>& inverseMass);

} // namespace StabilityLimits

} // namespace SELM

#endif
