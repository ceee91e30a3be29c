#ifndef SELM_CHANNEL_FLOW_H_
#define SELM_CHANNEL_FLOW_H_

#include "selm/ChannelGrid.h"
#include <array>
#include <vector>

namespace SELM {

/**
 * The flow imposed on the channel: a uniform body force f on the fluid (a mean pressure gradient, force per
 * volume) and the tangential velocities of the two walls, all along x and y (a z body force would be balanced
 * by the walls' pressure; the walls do not move through themselves).
 *
 * In the discretisation both are one constant forcing of the u and v equations. The walls enter the face
 * Laplacian's wall rows: u and v are odd about a wall moving at U, so the ghost value below the first level is
 * 2U - u_0 and Lf u becomes Lf_0 u + b with b_0 = 2U_lower/h^2, b_{Nz-1} = 2U_upper/h^2 (Lf_0 the Laplacian of
 * walls at rest). Both f and b are uniform in x and y, so they live in the mean (kx = ky = 0) mode of u and v,
 * which is divergence-free and which the projection leaves alone: P (f + mu b) = f + mu b. Every scheme then
 * adds the same constant c = f + mu b to its forcing (Crank-Nicolson's mu/2 Lf on each time level makes mu b in
 * all), the steady flow solves -mu Lf_0 u = c, and since the dynamics is linear the fluctuations about that flow
 * are exactly those at rest.
 */
struct ChannelFlow {
    std::array<double, 2> bodyForce{{0.0, 0.0}};  ///< f (kJ/mol/nm^4 = Da/(nm^2 ps^2)), x and y
    std::array<double, 2> lowerWall{{0.0, 0.0}};  ///< the velocity of the wall at z = 0 (nm/ps), x and y
    std::array<double, 2> upperWall{{0.0, 0.0}};  ///< the velocity of the wall at z = Nz h (nm/ps), x and y

    bool operator==(const ChannelFlow& o) const { return bodyForce == o.bodyForce && lowerWall == o.lowerWall && upperWall == o.upperWall; }
    bool operator!=(const ChannelFlow& o) const { return !(*this == o); }
    /** No body force and walls at rest: the schemes' forcing gets nothing. */
    bool atRest() const { return *this == ChannelFlow(); }

    /**
     * c = f + mu b on the mean column of u and v, by (component c, level k) at c Nz + k: f_c everywhere, plus
     * 2 mu U_c/h^2 on the wall rows.
     */
    std::vector<double> forcingColumn(const ChannelGrid& grid, double viscosity) const;

    /** Throws Error naming the first value that is not finite. */
    void validate() const;
};

} // namespace SELM

#endif
