#include "selm/StateChecks.h"
#include "selm/Error.h"
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace SELM {
namespace StateChecks {

void throwOutsideChannel(const ChannelGrid& grid, int particle, const OpenMM::Vec3& r, const char* when, std::uint64_t step) {
    std::ostringstream m;
    if (!std::isfinite(r[0]) || !std::isfinite(r[1])) {
        m << "the simulation became unstable at step " << step << ": particle " << particle << " has the position (" << r[0] << ", " << r[1] << ", "
          << r[2] << ") nm " << when << ". Check the forces and the step size.";
        throw Error(m.str());
    }
    m << "particle " << particle << " is outside the channel " << when << " (step " << step << "): z = " << r[2]
      << " nm, but coupled particles must stay within 0 < z < " << grid.lengthZ()
      << " nm (walls at z = 0 and z = Nz*h). Keep particles off the walls with a wall repulsion (CustomExternalForce) or use a smaller step.";
    throw Error(m.str());
}

void particlesFinite(const CoupledParticles& particles, const std::vector<OpenMM::Vec3>& positions, const std::vector<OpenMM::Vec3>& velocities,
                     std::uint64_t step) {
    for (int i : particles.index)
        for (int c = 0; c < 3; c++)
            if (!std::isfinite(positions[i][c]) || !std::isfinite(velocities[i][c])) {
                std::ostringstream m;
                m << "the simulation became unstable at step " << step << ": particle " << i << " has position (" << positions[i][0] << ", "
                  << positions[i][1] << ", " << positions[i][2] << ") nm and velocity (" << velocities[i][0] << ", " << velocities[i][1] << ", "
                  << velocities[i][2] << ") nm/ps. Check the forces and the step size.";
                throw Error(m.str());
            }
}

void forcesFinite(const CoupledParticles& particles, const std::vector<OpenMM::Vec3>& forces, const std::string& where) {
    for (int i : particles.index)
        for (int c = 0; c < 3; c++)
            if (!std::isfinite(forces[i][c])) {
                std::ostringstream m;
                m << where << "the force on particle " << i << " is not finite: its " << "xyz"[c] << " component is " << forces[i][c]
                  << " kJ/mol/nm (force (" << forces[i][0] << ", " << forces[i][1] << ", " << forces[i][2]
                  << ")); forces must be finite. Check the System's forces (an expression evaluated outside its domain, a singular potential).";
                throw Error(m.str());
            }
}

void fluidFinite(const FaceField& fluid, std::uint64_t step) {
    if (!std::isfinite(dot(fluid, fluid))) {
        std::ostringstream m;
        m << "the simulation became unstable at step " << step << ": the fluid velocity is not finite";
        throw Error(m.str());
    }
}

double spreadLimit(std::size_t coupled) { return std::sqrt(std::numeric_limits<double>::max() / (3.0 * (double) std::max<std::size_t>(1, coupled))); }

void impulsesInRange(const CoupledParticles& particles, const std::vector<OpenMM::Vec3>& values, const std::vector<OpenMM::Vec3>& forces,
                     const std::vector<OpenMM::Vec3>& kicked, std::uint64_t step) {
    const double limit = spreadLimit(particles.size());
    for (std::size_t p = 0; p < particles.size(); p++)
        for (int c = 0; c < 3; c++)
            if (!(std::abs(values[p][c]) <= limit)) {
                const int i = particles.index[p];
                const OpenMM::Vec3 &f = forces[i], &v = kicked[p];
                std::ostringstream m;
                m << "at step " << step << " the force on particle " << i << " is too large for the step to stay finite: the drag exchange's impulse on it has the "
                  << "xyz"[c] << " component " << values[p][c] << " Da nm/ps, beyond " << limit
                  << " (past it the exchange's sums over the particles overflow a double); its force is (" << f[0] << ", " << f[1] << ", " << f[2]
                  << ") kJ/mol/nm, its mass " << particles.mass[p] << " Da and its velocity after the kick (" << v[0] << ", " << v[1] << ", " << v[2]
                  << ") nm/ps. Check the System's forces and masses, or use a smaller step.";
                throw Error(m.str());
            }
}

} // namespace StateChecks
} // namespace SELM
