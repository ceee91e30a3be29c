// Interpolation Gamma u and spreading Lambda F (the core's KernelCoupling) with the stencils of locateStencils.
// A face field's component c sits at [(k NX + i) NY + j] (k < NZ for u, v; k < NZ-1 for w): z planes, so that
// the xy transforms take contiguous planes. Spreading adds fixed-point shares with 64-bit atomics (as OpenMM's
// own forces): integer sums do not depend on the order, so every run gives the same bits. The fixed-point scale
// is a power of two chosen from the largest value spread, so every share keeps some 50 significant bits.

#pragma OPENCL EXTENSION cl_khr_int64_base_atomics : enable

#define PLANE (NX * NY)

double gatherComponent(__global const double* restrict f, __global const int* restrict si, __global const double* restrict sw,
                       __global const int* restrict sc, int p, int c) {
    const int ax = 6 * p + xAxisOf(c), ay = 6 * p + yAxisOf(c), az = 6 * p + zAxisOf(c);
    const int nzPoints = sc[az];
    if (nzPoints == WIDTH) {
        // The order of the core's unrolled sums: one run of z values per x row, then the rows pairwise.
        double run[WIDTH][WIDTH];
        for (int a = 0; a < WIDTH; a++)
            for (int m = 0; m < WIDTH; m++)
                run[a][m] = 0.0;
        for (int a = 0; a < WIDTH; a++) {
            const int i = si[ax * WIDTH + a];
            const double wx = sw[ax * WIDTH + a];
            for (int b = 0; b < WIDTH; b++) {
                const int j = si[ay * WIDTH + b];
                const double wxy = wx * sw[ay * WIDTH + b];
                for (int m = 0; m < WIDTH; m++)
                    run[a][m] += wxy * f[(si[az * WIDTH + m] * NX + i) * NY + j];
            }
        }
        double total[WIDTH];
        for (int m = 0; m < WIDTH; m++)
            total[m] = ((run[0][m] + run[1][m]) + (run[2][m] + run[3][m])) * sw[az * WIDTH + m];
        return (total[0] + total[1]) + (total[2] + total[3]);
    }
    double sum = 0.0;
    for (int a = 0; a < WIDTH; a++) {
        const int i = si[ax * WIDTH + a];
        double sumY = 0.0;
        for (int b = 0; b < WIDTH; b++) {
            const int j = si[ay * WIDTH + b];
            double sumZ = 0.0;
            for (int m = 0; m < nzPoints; m++)
                sumZ += sw[az * WIDTH + m] * f[(si[az * WIDTH + m] * NX + i) * NY + j];
            sumY += sw[ay * WIDTH + b] * sumZ;
        }
        sum += sw[ax * WIDTH + a] * sumY;
    }
    return sum;
}

// out[3p + c] = (Gamma u)_c at coupled slot p (0 elsewhere).
__kernel void interpolate(__global const double* restrict u, __global const double* restrict v, __global const double* restrict w,
                          __global const mixed4* restrict velm, int numSlots, __global const int* restrict si, __global const double* restrict sw,
                          __global const int* restrict sc, __global double* restrict out) {
    for (int p = get_global_id(0); p < numSlots; p += get_global_size(0)) {
        const int coupled = (p < NUM_ATOMS && velm[p].w != 0);
        out[3 * p] = coupled ? gatherComponent(u, si, sw, sc, p, 0) : 0.0;
        out[3 * p + 1] = coupled ? gatherComponent(v, si, sw, sc, p, 1) : 0.0;
        out[3 * p + 2] = coupled ? gatherComponent(w, si, sw, sc, p, 2) : 0.0;
    }
}

// scale[0] <- the fixed-point scale for spreading q: sum_p |q_p| / h^3 over the coupled slots bounds any face's sum,
// and the scale keeps it below 2^62. One work-group.
__kernel void spreadScale(__global const double* restrict q, int numValues, __global double* restrict scale, __local double* restrict largest) {
    double m = 0.0;
    for (int i = get_local_id(0); i < numValues; i += get_local_size(0))
        m = fmax(m, fabs(q[i]));
    // NaN compares false: a non-finite value poisons the scale, and the spread field, below.
    for (int i = get_local_id(0); i < numValues; i += get_local_size(0))
        if (!isfinite(q[i]))
            m = INFINITY;
    largest[get_local_id(0)] = m;
    barrier(CLK_LOCAL_MEM_FENCE);
    for (int stride = get_local_size(0) / 2; stride > 0; stride /= 2) {
        if (get_local_id(0) < stride)
            largest[get_local_id(0)] = fmax(largest[get_local_id(0)], largest[get_local_id(0) + stride]);
        barrier(CLK_LOCAL_MEM_FENCE);
    }
    if (get_local_id(0) == 0) {
        const double bound = NUM_COUPLED * largest[0] * INV_VOLUME;
        scale[0] = (bound == 0.0 ? 1.0 : isfinite(bound) ? ldexp(1.0, 62 - (ilogb(bound) + 1)) : 0.0);
    }
}

// accumulator[component offset + face] += q_c w / h^3 in fixed point, for every coupled slot.
__kernel void spreadFixed(__global const double* restrict q, __global const mixed4* restrict velm, __global const int* restrict si,
                          __global const double* restrict sw, __global const int* restrict sc, __global const double* restrict scale,
                          __global long* restrict accumulator) {
    const double s = scale[0];
    for (int p = get_global_id(0); p < NUM_ATOMS; p += get_global_size(0)) {
        if (velm[p].w == 0 || s == 0.0)
            continue;
        for (int c = 0; c < 3; c++) {
            const int ax = 6 * p + xAxisOf(c), ay = 6 * p + yAxisOf(c), az = 6 * p + zAxisOf(c);
            const double F = q[3 * p + c] * INV_VOLUME;
            __global long* f = accumulator + c * PLANE * NZ;
            for (int a = 0; a < WIDTH; a++) {
                const int i = si[ax * WIDTH + a];
                for (int b = 0; b < WIDTH; b++) {
                    const int j = si[ay * WIDTH + b];
                    const double wxy = sw[ax * WIDTH + a] * sw[ay * WIDTH + b];
                    for (int m = 0; m < sc[az]; m++) {
                        const long share = (long) round((wxy * (F * sw[az * WIDTH + m])) * s);
                        if (share != 0)
                            atom_add((volatile __global long*) &f[(si[az * WIDTH + m] * NX + i) * NY + j], share);
                    }
                }
            }
        }
    }
}

// The accumulated shares into a face field (added to it, or overwriting it), clearing the accumulator for the next
// spread. A scale of 0 marks a non-finite spread: the field becomes NaN.
__kernel void takeSpread(__global long* restrict accumulator, __global const double* restrict scale, int overwrite,
                         __global double* restrict u, __global double* restrict v, __global double* restrict w) {
    const double s = scale[0];
    for (int f = get_global_id(0); f < 3 * PLANE * NZ; f += get_global_size(0)) {
        const int c = f / (PLANE * NZ), inComponent = f - c * PLANE * NZ;
        if (c == 2 && inComponent >= PLANE * (NZ - 1))
            continue;
        __global double* out = (c == 0 ? u : c == 1 ? v : w);
        const double value = (s == 0.0 ? NAN : (double) accumulator[f] / s);
        out[inComponent] = (overwrite ? 0.0 : out[inComponent]) + value;
        accumulator[f] = 0;
    }
}
