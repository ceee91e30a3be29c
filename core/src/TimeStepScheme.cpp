#include "selm/TimeStepScheme.h"
#include <cmath>

namespace SELM {

std::unique_ptr<TimeStepScheme> TimeStepScheme::create(const ChannelParameters& parameters, const CoupledParticles& particles) {
    if (parameters.fluidScheme == FluidSchemeType::SteadyStokes)
        return std::make_unique<OverdampedStokesStep>(parameters, particles);
    return std::make_unique<InertialSplitting>(parameters, particles);
}

} // namespace SELM
