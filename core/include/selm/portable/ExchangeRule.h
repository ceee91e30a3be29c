/*
 * The implicit exchanges' preconditioner (ImpulseSolver.h), for the host's iteration and the device's kernels.
 */
#ifndef SELM_EXCHANGE_RULE_H_
#define SELM_EXCHANGE_RULE_H_

#include "selm/portable/Portable.h"

/*
 * The Jacobi diagonal of I + c W for one particle and component: 1 + c (1/m + (2/3) sum w^2 / (rho h^3)), 2/3 being
 * the share of an isotropic kernel's spread that survives the projection. At least 1, so the solve's error is at
 * most its residual.
 */
SELM_PORTABLE double selmJacobiDiagonal(double c, double inverseMass, double squaredWeightSum, double density, double cellVolume) {
    return 1.0 + c * (inverseMass + (2.0 / 3.0) * squaredWeightSum / (density * cellVolume));
}

/*
 * The same for the symmetric form I + c S W S of unequal drags (DragExchange.h), s the particle's drag scale: its
 * diagonal is 1 + c s^2 W_ii. s = 1 gives selmJacobiDiagonal's value exactly.
 */
SELM_PORTABLE double selmScaledJacobiDiagonal(double c, double dragScale, double inverseMass, double squaredWeightSum, double density, double cellVolume) {
    return selmJacobiDiagonal(c * (dragScale * dragScale), inverseMass, squaredWeightSum, density, cellVolume);
}

#endif
