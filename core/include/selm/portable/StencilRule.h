/*
 * One axis of a particle's stencil on the staggered grid (KernelStencil.h): periodic in x and y; along z the points
 * outside the column (the channel's levels, or the interior w faces) are dropped and the rest renormalised to sum 1,
 * the paper's wall rule (Sec. 2), and a stencil cut by a wall is padded back to the kernel's width with zero weights
 * on points of the same column where the column holds a whole kernel.
 */
#ifndef SELM_STENCIL_RULE_H_
#define SELM_STENCIL_RULE_H_

#include "selm/portable/PeskinWeights.h"

#define SELM_MAX_KERNEL_WIDTH 6

/*
 * The points of the axis at `coordinate` (grid units of this axis' points): periodic over n points, or a column of
 * `length` points. Returns the number of points written to index[] and weight[] (the kernel's width, or fewer where
 * a short column cuts the kernel).
 */
SELM_PORTABLE int selmLocateAxis(int kernelType, double coordinate, int n, int periodic, int length, int* index, double* weight) {
    const int width = selmKernelWidth(kernelType);
    int first;
    double w[SELM_MAX_KERNEL_WIDTH];
    selmKernelWeights(kernelType, coordinate, &first, w);
    if (periodic) {
        /* Most stencils lie inside the box; the others wrap (the integer modulo is slow, so only for them). */
        const int inside = (first >= 0 && first + width <= n);
        for (int m = 0; m < width; m++) {
            const int k = first + m;
            index[m] = (inside ? k : ((k % n) + n) % n);
            weight[m] = w[m];
        }
        return width;
    }
    double sum = 0.0;
    int count = 0;
    for (int m = 0; m < width; m++) {
        const int k = first + m;
        if (k < 0 || k >= length || w[m] == 0.0)
            continue;
        index[count] = k;
        weight[count] = w[m];
        sum += w[m];
        count++;
    }
    for (int m = 0; m < count; m++)
        weight[m] /= sum;
    /* Where the column holds a whole kernel, widen a cut stencil back to the full width with zero weights on points
       inside the column (0 * value adds nothing, and the points belong to the particle's own column). */
    if (count < width && length >= width) {
        const int start0 = index[0], start = (start0 < length - width ? start0 : length - width);
        double kept[SELM_MAX_KERNEL_WIDTH];
        for (int m = 0; m < count; m++)
            kept[m] = weight[m];
        for (int m = 0; m < width; m++) {
            const int k = start + m;
            index[m] = k;
            weight[m] = (k >= start0 && k < start0 + count) ? kept[k - start0] : 0.0;
        }
        count = width;
    }
    return count;
}

#endif
