#include "selm/ParticleDrags.h"
#include <algorithm>
#include <cmath>

namespace SELM {

ParticleDrags::ParticleDrags(const ChannelParameters& p, const CoupledParticles& particles) : reference(p.drag), uniform(true) {
    const std::size_t n = particles.size();
    std::vector<double> drags(n);
    for (std::size_t k = 0; k < n; k++)
        drags[k] = p.dragOf(particles.index[k]);
    if (n > 0)
        reference = *std::max_element(drags.begin(), drags.end());
    scale.resize(n);
    inverse.resize(n);
    for (std::size_t k = 0; k < n; k++) {
        // Upsilon_i / reference is exactly 1 for the largest drags, and so are its root and the arithmetic it enters.
        scale[k] = std::sqrt(drags[k] / reference);
        inverse[k] = 1.0 / drags[k];
        uniform &= (scale[k] == 1.0);
    }
}

} // namespace SELM
