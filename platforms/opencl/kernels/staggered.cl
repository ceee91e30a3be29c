// The staggered operators of the pressure projection (the core's StaggeredOperators) on z-plane layouts; cells at
// [(k NX + i) NY + j] like u and v. The sums are in the core's order.

__kernel void divergence(__global const double* restrict u, __global const double* restrict v, __global const double* restrict w,
                         __global double* restrict div) {
    for (int cell = get_global_id(0); cell < PLANE * NZ; cell += get_global_size(0)) {
        const int k = cell / PLANE, i = (cell / NY) % NX, j = cell % NY;
        const int ip = (i + 1) % NX, jp = (j + 1) % NY;
        const double du = u[(k * NX + ip) * NY + j] - u[cell], v1 = v[(k * NX + i) * NY + jp], v0 = v[cell];
        const double above = (k < NZ - 1 ? w[cell] : 0.0), below = (k > 0 ? w[cell - PLANE] : 0.0);
        div[cell] = (NZ == 1 ? INV_H * (du + v1 - v0) : INV_H * (du + v1 - v0 + above - below));
    }
}

// out += (1/h) G p.
__kernel void addGradient(__global const double* restrict p, __global double* restrict u, __global double* restrict v, __global double* restrict w) {
    for (int cell = get_global_id(0); cell < PLANE * NZ; cell += get_global_size(0)) {
        const int k = cell / PLANE, i = (cell / NY) % NX, j = cell % NY;
        const int im = (i + NX - 1) % NX, jm = (j + NY - 1) % NY;
        const double pc = p[cell];
        u[cell] += INV_H * (pc - p[(k * NX + im) * NY + j]);
        v[cell] += INV_H * (pc - p[(k * NX + i) * NY + jm]);
        if (k < NZ - 1)
            w[cell] += INV_H * (p[cell + PLANE] - pc);
    }
}

// f *= a over one component of n values; a non-finite result raises flag bit `bit`.
__kernel void scaleComponent(__global double* restrict f, int n, double a, __global int* restrict flags, int bit) {
    for (int i = get_global_id(0); i < n; i += get_global_size(0)) {
        f[i] *= a;
        if (!isfinite(f[i]))
            atomic_or(&flags[0], bit);
    }
}

// self += a x over one component of n values.
__kernel void addScaledComponent(__global double* restrict self, double a, __global const double* restrict x, int n) {
    for (int i = get_global_id(0); i < n; i += get_global_size(0))
        self[i] += a * x[i];
}
