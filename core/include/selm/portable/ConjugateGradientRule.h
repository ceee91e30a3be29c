/*
 * The decisions of the preconditioned conjugate-gradient iteration (ConjugateGradients.h), for the host's loop
 * and the device's kernels: when it stops, and why.
 */
#ifndef SELM_CONJUGATE_GRADIENT_RULE_H_
#define SELM_CONJUGATE_GRADIENT_RULE_H_

#include "selm/portable/Portable.h"

/* The state of a solve; the host's ConjugateGradientResult::Status has the same values. */
#define SELM_CG_RUNNING 0
#define SELM_CG_CONVERGED 1
#define SELM_CG_NOT_FINITE 2
#define SELM_CG_NOT_CONVERGED 3

/*
 * After iteration `iteration` (from 1) left the residual norm |r|: it stops when |r| is not finite, when
 * |r| <= tolerance |b|, or at maxIterations; otherwise it runs on.
 */
SELM_PORTABLE int selmConjugateGradientStatus(double residualNorm, double rhsNorm, double tolerance, int iteration, int maxIterations) {
    if (!isfinite(residualNorm))
        return SELM_CG_NOT_FINITE;
    if (residualNorm <= tolerance * rhsNorm)
        return SELM_CG_CONVERGED;
    if (iteration >= maxIterations)
        return SELM_CG_NOT_CONVERGED;
    return SELM_CG_RUNNING;
}

#endif
