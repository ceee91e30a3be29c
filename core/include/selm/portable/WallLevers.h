/*
 * How the wall shear stress (WallShearStress.h) splits a force on the fluid's mean column between the two walls: a
 * force at level k (height z_k = (k + 1/2) h of a channel Nz h high) goes to the lower wall with the weight
 * 1 - z_k/H and to the upper one with z_k/H, the lever rule of the steady Stokes flow between the walls. Both
 * backends weigh the mean columns with these (the host in its loops, the device in its reduction and mode kernels).
 */
#ifndef SELM_WALL_LEVERS_H_
#define SELM_WALL_LEVERS_H_

#include "selm/portable/Portable.h"

SELM_PORTABLE double selmUpperWallLever(int k, int nz) { return (k + 0.5) / nz; }
SELM_PORTABLE double selmLowerWallLever(int k, int nz) { return 1.0 - selmUpperWallLever(k, nz); }

#endif
