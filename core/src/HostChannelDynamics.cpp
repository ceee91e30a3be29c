#include "selm/HostChannelDynamics.h"

namespace SELM {

HostChannelDynamics::HostChannelDynamics(const ChannelParameters& parameters, const std::vector<double>& masses, std::uint64_t seed,
                                         const Execution& execution)
    : ChannelDynamics(parameters, masses, seed, [&execution](const ChannelParameters& p, const CoupledParticles& particles) {
          return std::make_unique<HostStepBackend>(p, particles, execution);
      }) {}

void HostChannelDynamics::steadyVelocities(std::vector<OpenMM::Vec3>& positions, const std::vector<OpenMM::Vec3>& forces,
                                           std::vector<OpenMM::Vec3>& velocities) {
    probeVelocities_.resize(positions.size());
    bind(positions, probeVelocities_, forces);
    steadyVelocities(forces, velocities);
}

} // namespace SELM
