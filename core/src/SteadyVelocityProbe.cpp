#include "selm/SteadyVelocityProbe.h"
#include "selm/StateChecks.h"

namespace SELM {

using OpenMM::Vec3;

void SteadyVelocityProbe::velocities(std::uint64_t step, const std::vector<Vec3>& positions, const std::vector<Vec3>& forces,
                                     std::vector<Vec3>& velocities) {
    StateChecks::forcesFinite(particles_, forces, "computeSteadyVelocities: ");
    const std::size_t n = particles_.size();
    positions_.resize(n);
    forces_.resize(n);
    for (std::size_t p = 0; p < n; p++) {
        const int i = particles_.index[p];
        StateChecks::insideChannel(parameters_.grid, i, positions[i], "in the steady-velocity probe", step);
        positions_[p] = positions[i];
        forces_[p] = forces[i];
    }
    coupling_.locate(positions_);
    if (flow_[0].empty())
        flow_ = FaceField(parameters_.grid);
    flow_.setZero();
    coupling_.spread(forces_, flow_);
    steady_.solver().solve(flow_, flow_);
    coupling_.interpolate(flow_, interpolated_);
    const double slip = (parameters_.fluidScheme == FluidSchemeType::SteadyStokes ? 0.0 : 1.0 / parameters_.drag);
    velocities.assign(positions.size(), Vec3());
    for (std::size_t p = 0; p < n; p++)
        velocities[particles_.index[p]] = interpolated_[p] + forces_[p] * slip;
}

} // namespace SELM
