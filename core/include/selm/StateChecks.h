#ifndef SELM_STATE_CHECKS_H_
#define SELM_STATE_CHECKS_H_

#include "selm/ChannelGrid.h"
#include "selm/CoupledParticles.h"
#include "selm/GridFields.h"
#include <cmath>
#include <cstdint>
#include <string>
#include <openmm/Vec3.h>

namespace SELM {

/**
 * The checks that stop a run which went wrong with a clear Error instead of a silent NaN or a kernel read outside
 * the grid: coupled particles inside the channel, positions, velocities and fluid finite.
 */
namespace StateChecks {

[[noreturn]] void throwOutsideChannel(const ChannelGrid& grid, int particle, const OpenMM::Vec3& r, const char* when, std::uint64_t step);

/** Particle `particle` of the System at r must be inside 0 < z < Nz*h; when says where in the step (for the message). */
inline void insideChannel(const ChannelGrid& grid, int particle, const OpenMM::Vec3& r, const char* when, std::uint64_t step) {
    if (!(r[2] > 0.0 && r[2] < grid.lengthZ() && std::isfinite(r[0]) && std::isfinite(r[1])))
        throwOutsideChannel(grid, particle, r, when, step);
}

/** Every coupled particle's position and velocity finite. */
void particlesFinite(const CoupledParticles& particles, const std::vector<OpenMM::Vec3>& positions, const std::vector<OpenMM::Vec3>& velocities,
                     std::uint64_t step);

/**
 * Every coupled particle's force finite; the Error names the particle and the component. where begins the message
 * ("at step 3 ", "computeSteadyVelocities: ").
 */
void forcesFinite(const CoupledParticles& particles, const std::vector<OpenMM::Vec3>& forces, const std::string& where);

/** The fluid velocity finite. */
void fluidFinite(const FaceField& fluid, std::uint64_t step);

/**
 * The largest component an impulse (or, in the quasi-steady step, a force) may have for the step's sums over the
 * coupled particles to stay finite: sqrt(DBL_MAX / (3 N)), so that the squared norm of all 3N components is a double.
 */
double spreadLimit(std::size_t coupled);

/**
 * Every coupled particle's share of what the step spreads (values[p], the exchange's right-hand side) has
 * components of at most spreadLimit: otherwise the Error names the first such particle (in coupled order), the
 * component, its force (forces: every particle of the System) and its velocity after the kick (kicked[p]), so
 * that a force too large for the step to stay finite is named as a non-finite one is.
 */
void impulsesInRange(const CoupledParticles& particles, const std::vector<OpenMM::Vec3>& values, const std::vector<OpenMM::Vec3>& forces,
                     const std::vector<OpenMM::Vec3>& kicked, std::uint64_t step);

} // namespace StateChecks

} // namespace SELM

#endif
