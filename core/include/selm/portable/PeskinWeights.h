/*
 * The weights of Peskin's kernels at the grid points nearest to a coordinate x (grid units, the points at the
 * integers): w[m] = phi(x - first - m) for m < width (PeskinKernel.h has the kernels and their references).
 */
#ifndef SELM_PESKIN_WEIGHTS_H_
#define SELM_PESKIN_WEIGHTS_H_

#include "selm/portable/Portable.h"

#define SELM_PESKIN3 0
#define SELM_PESKIN4 1
#define SELM_PESKIN6 2

SELM_PORTABLE int selmKernelWidth(int kernelType) { return kernelType == SELM_PESKIN3 ? 3 : kernelType == SELM_PESKIN4 ? 4 : 6; }

/*
 * Bao, Kaye & Peskin (2016): for the fractional offset r in [0, 1) the six weights of the points at distances r+2,
 * r+1, r, r-1, r-2, r-3 follow from the moment conditions and one quadratic equation.
 */
SELM_PORTABLE void selmSixPointWeights(double r, double* w) {
    const double K = 59.0 / 60.0 - sqrt(29.0) / 20.0;
    const double r2 = r * r, r3 = r2 * r;
    const double alpha = 28.0;
    const double beta = 9.0 / 4.0 - 1.5 * (K + r2) + (22.0 / 3.0 - 7.0 * K) * r - (7.0 / 3.0) * r3;
    const double gamma = 0.25 * ((161.0 / 36.0 - 59.0 / 6.0 * K + 5.0 * K * K) * 0.5 * r2 + (-109.0 / 24.0 + 5.0 * K) / 3.0 * r2 * r2 + (5.0 / 18.0) * r3 * r3);
    const double discriminant = beta * beta - 4.0 * alpha * gamma;
    const double pm3 = (-beta + sqrt(discriminant > 0.0 ? discriminant : 0.0)) / (2.0 * alpha); /* sign(3/2 - K) = +1 */
    w[5] = pm3;
    w[4] = -3.0 * pm3 - 1.0 / 16.0 + 0.125 * (K + r2) + (3.0 * K - 1.0) * r / 12.0 + r3 / 12.0;
    w[3] = 2.0 * pm3 + 0.25 + (4.0 - 3.0 * K) * r / 6.0 - r3 / 6.0;
    w[2] = 2.0 * pm3 + 5.0 / 8.0 - 0.25 * (K + r2);
    w[1] = -3.0 * pm3 + 0.25 - (4.0 - 3.0 * K) * r / 6.0 + r3 / 6.0;
    w[0] = pm3 - 1.0 / 16.0 + 0.125 * (K + r2) - (3.0 * K - 1.0) * r / 12.0 - r3 / 12.0;
}

/*
 * The weights of kernel `kernelType` at x; *first receives the index of the first point. x must be finite and well inside
 * int (the host checks it before).
 */
SELM_PORTABLE void selmKernelWeights(int kernelType, double x, int* first, double* w) {
    if (kernelType == SELM_PESKIN6) {
        const double base = floor(x);
        *first = (int) base - 2;
        selmSixPointWeights(x - base, w);
        return;
    }
    /* The square roots of the inner and outer branches are the same at every point of a stencil, so one evaluation
       gives all the weights. */
    if (kernelType == SELM_PESKIN4) {
        const double base = floor(x), r = x - base; /* distances r+1, r, 1-r, 2-r */
        const double q = sqrt(1.0 + 4.0 * r - 4.0 * r * r);
        *first = (int) base - 1;
        w[0] = (3.0 - 2.0 * r - q) / 8.0;
        w[1] = (3.0 - 2.0 * r + q) / 8.0;
        w[2] = (1.0 + 2.0 * r + q) / 8.0;
        w[3] = (1.0 + 2.0 * r - q) / 8.0;
        return;
    }
    *first = (int) floor(x - 0.5);
    const double t = x - (*first + 1); /* in [-1/2, 1/2): distances 1+t, t, 1-t */
    const double q = sqrt(1.0 - 3.0 * t * t);
    w[0] = (2.0 - 3.0 * t - q) / 6.0;
    w[1] = (1.0 + q) / 3.0;
    w[2] = (2.0 + 3.0 * t - q) / 6.0;
}

#endif
