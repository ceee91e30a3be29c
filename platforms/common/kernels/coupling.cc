// Interpolation Gamma u and spreading Lambda F (the core's KernelCoupling) through the stencils of stencils.cc, on the
// face fields of fields.cc. Spreading adds fixed-point shares with 64-bit atomics (as OpenMM's own forces do):
// integer sums do not depend on their order, so every run gives the same bits; the scale is a power of two chosen
// from a bound of the values spread (fixedPointScale).

// (Gamma f)_c at a slot; with projected, of f + (1/h) G pressure (a projected field P f = f + G p, without forming it).
DEVICE double gatherComponent(GLOBAL const double* RESTRICT f, GLOBAL const double* RESTRICT pressure, int projected, int slot, int c,
                              GLOBAL const int* RESTRICT index, GLOBAL const double* RESTRICT weight, GLOBAL const int* RESTRICT count) {
    const int ax = 6 * slot + xAxisOf(c), ay = 6 * slot + yAxisOf(c), az = 6 * slot + zAxisOf(c);
    const int nzPoints = count[az];
    GLOBAL const double* component = f + fieldOffset(c);
    double sum = 0.0;
    for (int a = 0; a < WIDTH; a++) {
        const int i = index[ax * WIDTH + a];
        const int im = (i + NX - 1) % NX;
        double sumY = 0.0;
        for (int b = 0; b < WIDTH; b++) {
            const int j = index[ay * WIDTH + b];
            const int jm = (j + NY - 1) % NY;
            double sumZ = 0.0;
            for (int m = 0; m < nzPoints; m++) {
                const int k = index[az * WIDTH + m];
                const int at = (k * NX + i) * NY + j;
                double value = component[at];
                if (projected)
                    value += INV_H * (c == 0 ? pressure[at] - pressure[(k * NX + im) * NY + j]
                                    : c == 1 ? pressure[at] - pressure[(k * NX + i) * NY + jm] : pressure[at + PLANE] - pressure[at]);
                sumZ += weight[az * WIDTH + m] * value;
            }
            sumY += weight[ay * WIDTH + b] * sumZ;
        }
        sum += weight[ax * WIDTH + a] * sumY;
    }
    return sum;
}

// accumulator[face] += F_c w / h^3 in fixed point (scale), for one slot's value F of component c.
DEVICE void spreadComponent(double F, int slot, int c, double scale, GLOBAL const int* RESTRICT index, GLOBAL const double* RESTRICT weight,
                            GLOBAL const int* RESTRICT count, GLOBAL mm_ulong* RESTRICT accumulator) {
    const int ax = 6 * slot + xAxisOf(c), ay = 6 * slot + yAxisOf(c), az = 6 * slot + zAxisOf(c);
    const double density = F * INV_VOLUME;
    GLOBAL mm_ulong* component = accumulator + fieldOffset(c);
    for (int a = 0; a < WIDTH; a++) {
        const int i = index[ax * WIDTH + a];
        for (int b = 0; b < WIDTH; b++) {
            const int j = index[ay * WIDTH + b];
            const double wxy = weight[ax * WIDTH + a] * weight[ay * WIDTH + b];
            for (int m = 0; m < count[az]; m++) {
                const mm_long share = (mm_long) round((wxy * (density * weight[az * WIDTH + m])) * scale);
                if (share != 0)
                    ATOMIC_ADD(&component[(index[az * WIDTH + m] * NX + i) * NY + j], (mm_ulong) share);
            }
        }
    }
}

DEVICE double takeShare(GLOBAL const mm_ulong* RESTRICT accumulator, int face, double scale) {
    return scale == 0.0 ? NAN : (double) (mm_long) accumulator[face] / scale;
}
