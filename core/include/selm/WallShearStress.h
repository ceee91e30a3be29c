#ifndef SELM_WALL_SHEAR_STRESS_H_
#define SELM_WALL_SHEAR_STRESS_H_

#include "selm/ChannelParameters.h"
#include "selm/ChannelTransforms.h"
#include "selm/GridFields.h"
#include "selm/Parallel.h"
#include <array>
#include <cstdint>
#include <openmm/Vec3.h>

namespace SELM {

/**
 * The lever moments of a step (x and y for each wall): M_wall = h sum_k lever_wall(k) (p_k - F_k), with the levers of
 * portable/WallLevers.h, F the mean column's rate of momentum change per volume over the fluid's part of the step,
 * rho (u'_k - u_k)/dt, and p the mean column of the forces the particles put on the fluid within that part (the
 * quasi-steady step's spread forces; none in the inertial step, whose exchange comes before).
 */
struct WallMoments {
    std::array<double, 2> lower{{0.0, 0.0}}, upper{{0.0, 0.0}};
    WallMoments& operator+=(const WallMoments& o);
};

/**
 * The tangential force per area that the fluid exerts on each wall, averaged over a step (docs/validation.md has the
 * derivation). The discrete momentum flux through a wall face is the viscous one at the scheme's time level, 2 mu
 * (u_0 - U_lower)/h from the wall rows of Lf (Crank-Nicolson: the step's average (u + u')/2; Euler-Maruyama: u; the
 * quasi-steady scheme: its flow), plus the random stress on the wall. The generators give the forcing g, not the
 * stresses: the stress of the mean column whose divergence is g is fixed up to a uniform stress, which carries no
 * momentum into the fluid. Its part with no uniform component sends a force at height z to the walls by the
 * lever rule, and with it the viscous fluxes cancel out of the sum exactly:
 *     tau_lower = mu (U_upper - U_lower)/H + f H/2 + M_lower - s,
 *     tau_upper = mu (U_lower - U_upper)/H + f H/2 + M_upper + s,
 * so tau_lower + tau_upper = f H + h sum_k (p_k - F_k): the momentum balance of the fluid holds to round-off at
 * every step. s is the uniform component, normal with variance 2 kT mu/(A H dt) (A = Nx Ny h^2), drawn from its
 * own stream: it is what the stochastic-stress generator's wall-to-wall stresses carry beyond g (independent of
 * g, so drawing it apart changes no distribution), and it gives the force between the walls the zero-frequency
 * noise 2 kT mu/(A H) that their friction mu A/H needs by the fluctuation-dissipation relation.
 */
namespace WallShearStress {

/** sqrt(2 kT mu/(A H dt)), the standard deviation of the uniform random stress s (0 at zero temperature). */
double uniformStressDeviation(const ChannelParameters& p);
/** The stresses (z = 0) of the step numbered `step` (seed: the dynamics') with these moments, under the step's parameters. */
void assemble(const ChannelParameters& p, const WallMoments& moments, std::uint64_t seed, std::uint64_t step, OpenMM::Vec3& lower, OpenMM::Vec3& upper);

/** scale h sum_k lever(k) mean_xy(f)(k) of u and v, summed over fixed blocks of columns in order (thread-count independent). */
WallMoments fieldMoments(const ChannelGrid& grid, const FaceField& f, double scale, const Parallel& parallel);
/** The same of the mean mode's columns of xy spectra (unnormalised, ChannelTransforms' layout). */
WallMoments modeMoments(const ChannelGrid& grid, const SpectralArray* spectra, double scale);

} // namespace WallShearStress
} // namespace SELM

#endif
