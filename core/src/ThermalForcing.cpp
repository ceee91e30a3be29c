#include "selm/ThermalForcing.h"
#include "selm/Error.h"
#include "selm/SpectralThermalForcing.h"
#include "selm/StochasticStressForcing.h"

namespace SELM {

std::unique_ptr<ThermalForcing> ThermalForcing::create(ThermalForcingType type, const ChannelTransforms& transforms) {
    if (type == ThermalForcingType::StochasticStress)
        return std::make_unique<StochasticStressForcing>(transforms.grid());
    return std::make_unique<SpectralThermalForcing>(transforms);
}

void ThermalForcing::addModes(const double*, double, SpectralArray*) {
    throw Error("this thermal forcing generator has no mode-space form (generatesModes() is false)");
}

} // namespace SELM
