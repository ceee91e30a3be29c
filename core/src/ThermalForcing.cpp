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

void ThermalForcing::addModes(const double* normals, double scale, const ChannelTransforms& transforms, SpectralArray* spectra, FaceField& scratch) {
    const ChannelGrid& g = transforms.grid();
    generate(normals, scale, scratch);
    for (int c = 0; c < 3; c++) {
        SpectralArray& modes = modeScratch_[c];
        if (modes.size() != g.numModes() * g.columnLength(c))
            modes = transforms.makeSpectrum(g.columnLength(c));
        transforms.forwardXY(g.columnLength(c), scratch[c].data(), modes.data());
        for (std::size_t i = 0; i < modes.size(); i++)
            spectra[c][i] += modes[i];
    }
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
