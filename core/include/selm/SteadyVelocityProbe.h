#ifndef SELM_STEADY_VELOCITY_PROBE_H_
#define SELM_STEADY_VELOCITY_PROBE_H_

#include "selm/ChannelParameters.h"
#include "selm/CoupledParticles.h"
#include "selm/StepBackend.h"
#include <cstdint>
#include <openmm/Vec3.h>
#include <vector>

namespace SELM {

/**
 * The deterministic steady response: for forces on every particle of the System (kJ/mol/nm), the velocities
 * (nm/ps) the coupled particles reach at steady state at their current positions, from one steady Stokes solve:
 * Gamma u + F_i/Upsilon_i with -mu Lf u + G p = Lambda F, D u = 0 (the grand mobility times F, with each particle's
 * own drag Upsilon_i; the slip is absent in the quasi-steady scheme, whose drag is infinite for every particle, so
 * that particle drags play no part in it). Fixed particles get 0. The fluid state is not
 * touched. Written once over the platform's StepBackend.
 */
namespace SteadyVelocityProbe {
/** step: the step count, for the message when a particle is outside the channel. */
void velocities(const ChannelParameters& parameters, const CoupledParticles& particles, StepBackend& backend, std::uint64_t step,
                const std::vector<OpenMM::Vec3>& forces, std::vector<OpenMM::Vec3>& velocities);
}

} // namespace SELM

#endif
