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
    OpenMM::Vec3 lower, upper;
    integrator.getWallVelocities(lower, upper);
    const OpenMM::Vec3 force = integrator.getFluidBodyForce();
    p.flow.bodyForce = {{force[0], force[1]}};
    p.flow.lowerWall = {{lower[0], lower[1]}};
    p.flow.upperWall = {{upper[0], upper[1]}};
    return p;
}

/** The dynamics' flow as the integrator's settings (z = 0). */
inline void flowSettings(const ChannelFlow& flow, OpenMM::Vec3& bodyForce, OpenMM::Vec3& lowerWall, OpenMM::Vec3& upperWall) {
    bodyForce = OpenMM::Vec3(flow.bodyForce[0], flow.bodyForce[1], 0.0);
    lowerWall = OpenMM::Vec3(flow.lowerWall[0], flow.lowerWall[1], 0.0);
    upperWall = OpenMM::Vec3(flow.upperWall[0], flow.upperWall[1], 0.0);
}

} // namespace SELM

#endif
