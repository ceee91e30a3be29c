// The stochastic-stress thermal forcing (the core's StochasticStressForcing): random stresses on the staggered stress
// points and their discrete divergence, the normals of stream FluidForcing in the host's order (per component: the x
// stresses one per face, the y stresses, then the z stresses by column and level, Nz+1 levels for u, v, Nz for w).
KERNEL void stochasticStressForcing(double scale, unsigned int s0, unsigned int s1, unsigned int k0, unsigned int k1, GLOBAL const double* RESTRICT zx,
                                    GLOBAL const double* RESTRICT ratio, GLOBAL double* RESTRICT out) {
    const double a = scale * INV_H, wall = sqrt(2.0);
    for (int f = GLOBAL_ID; f < FACES; f += GLOBAL_SIZE) {
        const int c = (f < V_OFFSET ? 0 : f < W_OFFSET ? 1 : 2), inComponent = f - fieldOffset(c), len = columnLength(c);
        const int k = inComponent / PLANE, i = (inComponent / NY) % NX, j = inComponent % NY;
        // This component's normals start after the earlier components' (2 per face plus the z stresses).
        int base = 0;
        for (int d = 0; d < c; d++)
            base += 2 * PLANE * columnLength(d) + PLANE * (d == 2 ? NZ : NZ + 1);
        const int faces = PLANE * len, levels = (c == 2 ? NZ : NZ + 1);
        const int here = (i * NY + j) * len + k, behindX = (((i + NX - 1) % NX) * NY + j) * len + k, behindY = (i * NY + (j + NY - 1) % NY) * len + k;
        double g = 0.0;
        g += a * (selmNormal((unsigned int) (base + here), STREAM_FLUID_FORCING, s0, s1, k0, k1, zx, ratio) -
                  selmNormal((unsigned int) (base + behindX), STREAM_FLUID_FORCING, s0, s1, k0, k1, zx, ratio));
        g += a * (selmNormal((unsigned int) (base + faces + here), STREAM_FLUID_FORCING, s0, s1, k0, k1, zx, ratio) -
                  selmNormal((unsigned int) (base + faces + behindY), STREAM_FLUID_FORCING, s0, s1, k0, k1, zx, ratio));
        const int column = base + 2 * faces + (i * NY + j) * levels;
        const double below = (c < 2 && k == 0 ? wall : 1.0) * selmNormal((unsigned int) (column + k), STREAM_FLUID_FORCING, s0, s1, k0, k1, zx, ratio);
        const double above = (c < 2 && k == len - 1 ? wall : 1.0) * selmNormal((unsigned int) (column + k + 1), STREAM_FLUID_FORCING, s0, s1, k0, k1, zx, ratio);
        g += a * (below - above);
        out[f] = g;
    }
}
