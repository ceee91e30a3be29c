#include "selm/SteadyVelocityProbe.h"
#include "selm/StateChecks.h"

namespace SELM {

void SteadyVelocityProbe::velocities(const ChannelParameters& parameters, const CoupledParticles& particles, StepBackend& b, std::uint64_t step,
                                     const std::vector<OpenMM::Vec3>& forces, std::vector<OpenMM::Vec3>& velocities) {
    StateChecks::forcesFinite(particles, forces, "computeSteadyVelocities: ");
    b.locateAtPositions(StepPoint::Probe, step);
    b.spreadForces(forces);
    b.solveStokes(StokesSolve::Steady, FieldRole::ProbeFlow, FieldRole::ProbeFlow);
    // The slip F_i/Upsilon_i with each particle's own drag; none in the quasi-steady scheme, whose drag is infinite.
    const double slip = (parameters.fluidScheme == FluidSchemeType::SteadyStokes ? 0.0 : 1.0);
    b.interpolateProbe(forces, slip, velocities);
}

} // namespace SELM
