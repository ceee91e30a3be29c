#ifndef SELM_HOST_CHANNEL_DYNAMICS_H_
#define SELM_HOST_CHANNEL_DYNAMICS_H_

#include "selm/ChannelDynamics.h"
#include "selm/Execution.h"
#include "selm/HostStepBackend.h"

namespace SELM {

/**
 * ChannelDynamics on the host backend (HostStepBackend), stepping particles held in the caller's arrays: the
 * Reference and CPU kernels' (OpenMM's platform data), or a test's or benchmark's.
 */
class HostChannelDynamics : public ChannelDynamics {
public:
    HostChannelDynamics(const ChannelParameters& parameters, const std::vector<double>& masses, std::uint64_t seed, const Execution& execution = Execution());

    /** The arrays (every particle of the System) the next calls act on; they must outlive those calls. */
    void bind(std::vector<OpenMM::Vec3>& positions, std::vector<OpenMM::Vec3>& velocities, const std::vector<OpenMM::Vec3>& forces) {
        host().bind(positions, velocities, forces);
    }
    using ChannelDynamics::step;
    /** bind, then one step. */
    void step(std::vector<OpenMM::Vec3>& positions, std::vector<OpenMM::Vec3>& velocities, const std::vector<OpenMM::Vec3>& forces) {
        bind(positions, velocities, forces);
        step();
    }
    using ChannelDynamics::particleKineticEnergy;
    double particleKineticEnergy(const std::vector<OpenMM::Vec3>& velocities) const { return particles().kineticEnergy(velocities); }
    using ChannelDynamics::steadyVelocities;
    /** The steady velocities for forces at these positions. */
    void steadyVelocities(std::vector<OpenMM::Vec3>& positions, const std::vector<OpenMM::Vec3>& forces, std::vector<OpenMM::Vec3>& velocities);

    HostStepBackend& host() { return static_cast<HostStepBackend&>(backend()); }
    const HostStepBackend& host() const { return static_cast<const HostStepBackend&>(backend()); }

private:
    std::vector<OpenMM::Vec3> probeVelocities_;  // bound by the probe, which reads no velocity
};

} // namespace SELM

#endif
