// The stencils of a particle at one slot (the core's StencilBuilder, KernelStencil.h): six 1D axes, x and y at integer
// and half-integer points and z for w and for u, v, each WIDTH points (selmLocateAxis: the walls' rule), at
// [(6 slot + axis) WIDTH + m], their counts at [6 slot + axis]; the sums of squared weights by component at
// [3 slot + c]. A position off the index-safe range (z beyond h/4 outside the channel, or not finite) gets empty
// stencils: the step's checks refuse it, and no index leaves the grid.

// The axes component c uses: u at (i, j+1/2, k+1/2), v at (i+1/2, j, k+1/2), w at (i+1/2, j+1/2, k+1).
DEVICE int xAxisOf(int c) { return c == 0 ? 0 : 1; }
DEVICE int yAxisOf(int c) { return 2 + (c == 1 ? 0 : 1); }
DEVICE int zAxisOf(int c) { return 4 + (c == 2 ? 0 : 1); }

DEVICE void emptyStencil(int slot, GLOBAL int* RESTRICT index, GLOBAL double* RESTRICT weight, GLOBAL int* RESTRICT count, GLOBAL double* RESTRICT squaredSums) {
    for (int a = 0; a < 6; a++) {
        for (int m = 0; m < WIDTH; m++) {
            index[(6 * slot + a) * WIDTH + m] = 0;
            weight[(6 * slot + a) * WIDTH + m] = 0.0;
        }
        count[6 * slot + a] = 0;
    }
    for (int c = 0; c < 3; c++)
        squaredSums[3 * slot + c] = 0.0;
}

DEVICE void locateSlot(double rx, double ry, double rz, int slot, GLOBAL int* RESTRICT index, GLOBAL double* RESTRICT weight, GLOBAL int* RESTRICT count,
                       GLOBAL double* RESTRICT squaredSums) {
    double x = rx * INV_H, y = ry * INV_H;
    x -= NX * floor(x / NX);
    y -= NY * floor(y / NY);
    const double z = rz * INV_H;
    if (!(x >= 0.0 && x <= NX && y >= 0.0 && y <= NY && z >= -0.25 && z <= NZ + 0.25)) {
        emptyStencil(slot, index, weight, count, squaredSums);
        return;
    }
    const double coordinate[6] = {x, x - 0.5, y, y - 0.5, z - 1.0, z - 0.5};
    const int period[6] = {NX, NX, NY, NY, 0, 0};
    const int length[6] = {NX, NX, NY, NY, NZ - 1, NZ};
    double sq[6];
    for (int a = 0; a < 6; a++) {
        int axisIndex[SELM_MAX_KERNEL_WIDTH];
        double axisWeight[SELM_MAX_KERNEL_WIDTH];
        const int n = selmLocateAxis(KERNEL_TYPE, coordinate[a], period[a], a < 4, length[a], axisIndex, axisWeight);
        sq[a] = 0.0;
        for (int m = 0; m < WIDTH; m++) {
            index[(6 * slot + a) * WIDTH + m] = (m < n ? axisIndex[m] : 0);
            weight[(6 * slot + a) * WIDTH + m] = (m < n ? axisWeight[m] : 0.0);
            if (m < n)
                sq[a] += axisWeight[m] * axisWeight[m];
        }
        count[6 * slot + a] = n;
    }
    for (int c = 0; c < 3; c++)
        squaredSums[3 * slot + c] = sq[xAxisOf(c)] * sq[yAxisOf(c)] * sq[zAxisOf(c)];
}
