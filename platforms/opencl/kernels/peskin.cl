// The 4-point Peskin kernel's weights and the wall rule (the core's PeskinKernel::weights and
// KernelCoupling::locateAxis): along z the points outside the column are dropped and the rest renormalised to sum 1,
// and a cut stencil is padded back to the full width with zero weights where the column holds a whole kernel.
// Stencils of a particle at slot p: axis a (0, 1: x at integer and half-integer points; 2, 3: y; 4: z of w;
// 5: z of u, v) at [(6 p + a) 4 + m].

#define WIDTH 4

void peskin4Weights(double x, int* first, double* w) {
    const double base = floor(x), r = x - base;
    const double q = sqrt(1.0 + 4.0 * r - 4.0 * r * r);
    *first = (int) base - 1;
    w[0] = (3.0 - 2.0 * r - q) / 8.0;
    w[1] = (3.0 - 2.0 * r + q) / 8.0;
    w[2] = (1.0 + 2.0 * r + q) / 8.0;
    w[3] = (1.0 + 2.0 * r - q) / 8.0;
}

// Periodic axes take length = n.
void locateAxis(double coordinate, int n, int periodic, int length, int* index, double* weight, int* count) {
    int first;
    double w[WIDTH];
    peskin4Weights(coordinate, &first, w);
    if (periodic) {
        const int inside = (first >= 0 && first + WIDTH <= n);
        for (int m = 0; m < WIDTH; m++) {
            const int k = first + m;
            index[m] = (inside ? k : ((k % n) + n) % n);
            weight[m] = w[m];
        }
        *count = WIDTH;
        return;
    }
    double sum = 0.0;
    int c = 0;
    for (int m = 0; m < WIDTH; m++) {
        const int k = first + m;
        if (k < 0 || k >= length || w[m] == 0.0)
            continue;
        index[c] = k;
        weight[c] = w[m];
        sum += w[m];
        c++;
    }
    for (int m = 0; m < c; m++)
        weight[m] /= sum;
    if (c < WIDTH && length >= WIDTH) {
        const int start0 = index[0], start = min(start0, length - WIDTH);
        double kept[WIDTH];
        for (int m = 0; m < c; m++)
            kept[m] = weight[m];
        for (int m = 0; m < WIDTH; m++) {
            const int k = start + m;
            index[m] = k;
            weight[m] = (k >= start0 && k < start0 + c) ? kept[k - start0] : 0.0;
        }
        c = WIDTH;
    }
    *count = c;
}

// The axes component c uses: u at (i, j+1/2, k+1/2), v at (i+1/2, j, k+1/2), w at (i+1/2, j+1/2, k+1).
int xAxisOf(int c) { return c == 0 ? 0 : 1; }
int yAxisOf(int c) { return 2 + (c == 1 ? 0 : 1); }
int zAxisOf(int c) { return 4 + (c == 2 ? 0 : 1); }

__kernel void locateStencils(__global const double* restrict positions, __global const mixed4* restrict velm, int numAtoms,
                             __global int* restrict stencilIndex, __global double* restrict stencilWeight, __global int* restrict stencilCount,
                             __global double* restrict squaredWeightSums) {
    for (int p = get_global_id(0); p < numAtoms; p += get_global_size(0)) {
        if (velm[p].w == 0)
            continue;
        double x = positions[3 * p] / H, y = positions[3 * p + 1] / H;
        x -= NX * floor(x / NX);
        y -= NY * floor(y / NY);
        const double z = positions[3 * p + 2] / H;
        if (!(x >= 0.0 && x <= NX && y >= 0.0 && y <= NY && z >= -0.25 && z <= NZ + 0.25)) {
            // No index from a position off the grid (NaN fails every comparison): an empty stencil, and the step's
            // flags (outside the channel, not finite) stop the run when it ends, as the core's StencilBuilder refuses it.
            for (int a = 0; a < 6; a++) {
                for (int m = 0; m < WIDTH; m++) {
                    stencilIndex[(6 * p + a) * WIDTH + m] = 0;
                    stencilWeight[(6 * p + a) * WIDTH + m] = 0.0;
                }
                stencilCount[6 * p + a] = 0;
            }
            for (int c = 0; c < 3; c++)
                squaredWeightSums[3 * p + c] = 0.0;
            continue;
        }
        const double coordinate[6] = {x, x - 0.5, y, y - 0.5, z - 1.0, z - 0.5};
        const int n[6] = {NX, NX, NY, NY, 0, 0};
        const int length[6] = {NX, NX, NY, NY, NZ - 1, NZ};
        for (int a = 0; a < 6; a++) {
            int index[WIDTH], count;
            double weight[WIDTH];
            locateAxis(coordinate[a], n[a], a < 4, length[a], index, weight, &count);
            for (int m = 0; m < WIDTH; m++) {
                stencilIndex[(6 * p + a) * WIDTH + m] = (m < count ? index[m] : 0);
                stencilWeight[(6 * p + a) * WIDTH + m] = (m < count ? weight[m] : 0.0);
            }
            stencilCount[6 * p + a] = count;
        }
        for (int c = 0; c < 3; c++) {
            double product = 1.0;
            const int axes[3] = {xAxisOf(c), yAxisOf(c), zAxisOf(c)};
            for (int t = 0; t < 3; t++) {
                double sq = 0.0;
                for (int m = 0; m < stencilCount[6 * p + axes[t]]; m++) {
                    const double w = stencilWeight[(6 * p + axes[t]) * WIDTH + m];
                    sq += w * w;
                }
                product *= sq;
            }
            squaredWeightSums[3 * p + c] = product;
        }
    }
}
