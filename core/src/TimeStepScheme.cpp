#include "selm/TimeStepScheme.h"

namespace SELM {

std::unique_ptr<TimeStepScheme> TimeStepScheme::create(const SchemeParts& parts) {
    if (parts.parameters.fluidScheme == FluidSchemeType::SteadyStokes)
        return std::make_unique<OverdampedStokesStep>(parts);
    return std::make_unique<InertialSplitting>(parts);
}

} // namespace SELM
