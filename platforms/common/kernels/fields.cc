// The staggered operators (the core's StaggeredOperators) and vector updates on fields of layout.cc, their sums in
// the core's order.

// div = D f.
KERNEL void divergence(GLOBAL const double* RESTRICT f, GLOBAL double* RESTRICT div) {
    for (int cell = GLOBAL_ID; cell < CELLS; cell += GLOBAL_SIZE) {
        const int k = cell / PLANE, i = (cell / NY) % NX, j = cell % NY;
        const int ip = (i + 1) % NX, jp = (j + 1) % NY;
        const double above = (k < NZ - 1 ? f[W_OFFSET + cell] : 0.0), below = (k > 0 ? f[W_OFFSET + cell - PLANE] : 0.0);
        div[cell] = divergenceOf(f[U_OFFSET + cell], f[U_OFFSET + (k * NX + ip) * NY + j], f[V_OFFSET + cell], f[V_OFFSET + (k * NX + i) * NY + jp], below, above);
    }
}

// out = in + (1/h) G p (the projection's correction; out may be in).
KERNEL void addGradient(GLOBAL const double* RESTRICT p, GLOBAL const double* in, GLOBAL double* out) {
    for (int cell = GLOBAL_ID; cell < CELLS; cell += GLOBAL_SIZE) {
        const int k = cell / PLANE, i = (cell / NY) % NX, j = cell % NY;
        const int im = (i + NX - 1) % NX, jm = (j + NY - 1) % NY;
        const double pc = p[cell];
        out[U_OFFSET + cell] = in[U_OFFSET + cell] + INV_H * (pc - p[(k * NX + im) * NY + j]);
        out[V_OFFSET + cell] = in[V_OFFSET + cell] + INV_H * (pc - p[(k * NX + i) * NY + jm]);
        if (k < NZ - 1)
            out[W_OFFSET + cell] = in[W_OFFSET + cell] + INV_H * (p[cell + PLANE] - pc);
    }
}

// out = a outIn + b Lf in + flowScale flow, with the no-slip wall rows (u, v odd about the walls; w = 0 on the wall
// faces); flow: the flow's forcing column of u and v (c NZ + k), the same in every column.
KERNEL void applyFaceLaplacian(GLOBAL const double* RESTRICT in, double b, GLOBAL const double* outIn, double a, double flowScale,
                               GLOBAL const double* RESTRICT flow, GLOBAL double* out) {
    const double bh2 = b * INV_H * INV_H;
    for (int f = GLOBAL_ID; f < FACES; f += GLOBAL_SIZE) {
        const int c = (f < V_OFFSET ? 0 : f < W_OFFSET ? 1 : 2), inComponent = f - fieldOffset(c), len = columnLength(c);
        const int k = inComponent / PLANE, i = (inComponent / NY) % NX, j = inComponent % NY;
        GLOBAL const double* x = in + fieldOffset(c);
        const double here = x[inComponent];
        const double east = x[(k * NX + (i + 1) % NX) * NY + j], west = x[(k * NX + (i + NX - 1) % NX) * NY + j];
        const double north = x[(k * NX + i) * NY + (j + 1) % NY], south = x[(k * NX + i) * NY + (j + NY - 1) % NY];
        const double ghost = (c == 2 ? 0.0 : -here);
        const double up = (k + 1 < len ? x[inComponent + PLANE] : ghost), down = (k > 0 ? x[inComponent - PLANE] : ghost);
        const double laplacian = east + west + north + south + down + up - 6.0 * here;
        const double result = (a == 0.0 ? 0.0 : a * outIn[f]) + bh2 * laplacian;
        out[f] = (flowScale != 0.0 && c < 2 ? result + flowScale * flow[c * NZ + k] : result);
    }
}

// out = self + a x (out may be self).
KERNEL void addScaled(GLOBAL const double* self, double a, GLOBAL const double* RESTRICT x, GLOBAL double* out) {
    for (int f = GLOBAL_ID; f < FACES; f += GLOBAL_SIZE)
        out[f] = self[f] + a * x[f];
}

// Work-group sums of u_f^2 (one partial per group).
KERNEL void squaredNormPartials(GLOBAL const double* RESTRICT u, GLOBAL double* RESTRICT partials) {
    LOCAL double scratch[BLOCK];
    double sum = 0.0;
    for (int f = GLOBAL_ID; f < FACES; f += GLOBAL_SIZE)
        sum += u[f] * u[f];
    sum = groupSum(sum, scratch);
    if (LOCAL_ID == 0)
        partials[GROUP_ID] = sum;
}

// The wall moments of u and v (the core's WallShearStress::fieldMoments): each group's sums of lever(k) f over its
// faces, times scale, into its slot of moments (4 values: lower x, lower y, upper x, upper y); the host adds the slots.
KERNEL void wallMomentPartials(GLOBAL const double* RESTRICT f, double scale, GLOBAL double* RESTRICT moments) {
    LOCAL double scratch[BLOCK];
    double sums[4] = {0.0, 0.0, 0.0, 0.0};
    for (int face = GLOBAL_ID; face < W_OFFSET; face += GLOBAL_SIZE) {
        const int c = (face < V_OFFSET ? 0 : 1), k = (face - fieldOffset(c)) / PLANE;
        sums[c] += selmLowerWallLever(k, NZ) * f[face];
        sums[2 + c] += selmUpperWallLever(k, NZ) * f[face];
    }
    for (int q = 0; q < 4; q++) {
        const double total = groupSum(sums[q], scratch);
        if (LOCAL_ID == 0)
            moments[4 * GROUP_ID + q] = scale * total;
    }
}

// out = field * amplitude, out of the normals of `stream` drawn in the host's storage order of faces ([(i NY + j) len + k]
// per component, u then v then w), as the host backend unpacks them.
KERNEL void fieldNormals(unsigned int stream, unsigned int s0, unsigned int s1, unsigned int k0, unsigned int k1, GLOBAL const double* RESTRICT zx,
                         GLOBAL const double* RESTRICT ratio, double amplitude, GLOBAL double* RESTRICT out) {
    for (int f = GLOBAL_ID; f < FACES; f += GLOBAL_SIZE) {
        const int c = (f < V_OFFSET ? 0 : f < W_OFFSET ? 1 : 2), inComponent = f - fieldOffset(c), len = columnLength(c);
        const int k = inComponent / PLANE, i = (inComponent / NY) % NX, j = inComponent % NY;
        const int hostOffset = (c == 0 ? 0 : c == 1 ? PLANE * NZ : 2 * PLANE * NZ);
        out[f] = amplitude * selmNormal((unsigned int) (hostOffset + (i * NY + j) * len + k), stream, s0, s1, k0, k1, zx, ratio);
    }
}

KERNEL void scaleField(GLOBAL double* RESTRICT f, double a) {
    for (int i = GLOBAL_ID; i < FACES; i += GLOBAL_SIZE)
        f[i] *= a;
}
