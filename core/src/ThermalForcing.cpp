#include "selm/ThermalForcing.h"
#include "selm/SpectralThermalForcing.h"
#include "selm/StochasticStressForcing.h"
#include <openmm/OpenMMException.h>

namespace SELM {

std::unique_ptr<ThermalForcing> ThermalForcing::create(ThermalForcingType type, const ChannelTransforms& transforms) {
    if (type == ThermalForcingType::StochasticStress)
        return std::make_unique<StochasticStressForcing>(transforms.grid());
    return std::make_unique<SpectralThermalForcing>(transforms);
}

void ThermalForcing::addModes(const double*, double, SpectralArray*) {
    throw OpenMM::OpenMMException("SELM: this thermal forcing generator has no mode-space form (generatesModes() is false)");
}

std::string ThermalForcing::name(ThermalForcingType type) { return type == ThermalForcingType::Spectral ? "spectral" : "stochastic-stress"; }

ThermalForcingType ThermalForcing::parse(const std::string& s) {
    if (s == "spectral")
        return ThermalForcingType::Spectral;
    if (s == "stochastic-stress")
        return ThermalForcingType::StochasticStress;
    throw OpenMM::OpenMMException("SELMChannelIntegrator: thermalForcing = '" + s + "' is unknown; the generators are 'spectral', 'stochastic-stress'");
}

} // namespace SELM
