#ifndef OPENMM_SELM_CHANNEL_PARAMETERS_FROM_INTEGRATOR_H_
#define OPENMM_SELM_CHANNEL_PARAMETERS_FROM_INTEGRATOR_H_

#include "SELMChannelIntegrator.h"
#include "selm/ChannelParameters.h"
#include "selm/SchemeNames.h"

namespace SELM {

/** The numerics core's view of the integrator's settings (what every platform kernel hands the core). */
inline ChannelParameters channelParameters(const SELMChannelIntegrator& integrator) {
    ChannelParameters p;
    const std::vector<int> n = integrator.getGridSize();
    p.grid = ChannelGrid(n[0], n[1], n[2], integrator.getGridSpacing());
    p.timeStep = integrator.getStepSize();
    p.temperature = integrator.getTemperature();
    p.fluidDensity = integrator.getFluidDensity();
    p.fluidViscosity = integrator.getFluidViscosity();
    p.drag = integrator.getDrag();
    const std::map<int, double>& drags = integrator.getParticleDrags();
    if (!drags.empty()) {
        p.particleDrags.assign((std::size_t) drags.rbegin()->first + 1, 0.0);
        for (const auto& d : drags)
            p.particleDrags[d.first] = d.second;
    }
    p.fluidScheme = fluidSchemes().parse(integrator.getFluidScheme());
    p.exchangeScheme = exchangeSchemes().parse(integrator.getExchangeScheme());
    p.exchangeTolerance = integrator.getExchangeTolerance();
    p.kernel = kernels().parse(integrator.getKernel());
    p.thermalForcing = thermalForcings().parse(integrator.getThermalForcing());
    return p;
}

} // namespace SELM

#endif
