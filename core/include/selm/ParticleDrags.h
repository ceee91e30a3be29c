#ifndef SELM_PARTICLE_DRAGS_H_
#define SELM_PARTICLE_DRAGS_H_

#include "selm/ChannelParameters.h"
#include "selm/CoupledParticles.h"
#include <vector>

namespace SELM {

/**
 * Each coupled particle's drag Upsilon_i (its own, ChannelParameters::particleDrags, or the integrator's drag), in the
 * form the exchange uses: Upsilon_i = reference s_i^2 with reference the largest of them, so that the exchange's
 * X = diag(Upsilon_i dt) is x S^2 with x = reference dt and S = diag(s_i), 0 < s_i <= 1 (DragExchange.h). Equal
 * drags give s_i = 1 exactly, and then the exchange's arithmetic is that of one drag, bit for bit.
 */
struct ParticleDrags {
    ParticleDrags(const ChannelParameters& parameters, const CoupledParticles& particles);

    double reference;            ///< the largest Upsilon_i (the integrator's drag when no particle is coupled)
    bool uniform;                ///< every s_i is 1
    std::vector<double> scale;   ///< s_i = sqrt(Upsilon_i / reference), by coupled particle
    std::vector<double> inverse; ///< 1 / Upsilon_i, by coupled particle (the steady probe's slip F_i / Upsilon_i)
};

} // namespace SELM

#endif
