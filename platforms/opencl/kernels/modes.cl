// The per-mode solves (the core's ModeStokesSolver and PressureProjection) on spectra laid out as z planes:
// level l of mode m (kx (NY/2+1) + ky) at [l MODES + m], double2. The factors are the core's, made once on the
// host: rows [1/d_i, l_i,i-1, ..., l_i,i-b] of b + 1 numbers per row.

#define MODES (NX * NYH)

double2 cmul(double2 a, double2 b) { return (double2) (a.x * b.x - a.y * b.y, a.x * b.y + a.y * b.x); }
double2 conjugate(double2 a) { return (double2) (a.x, -a.y); }

// In place, x <- A^-1 x for a banded LDL^T factor of n rows and bandwidth B (the core's BandedLDLT::solve).
void bandedSolve(__global const double* restrict f, int n, int B, double2* x) {
    for (int i = 1; i < n; i++)
        for (int d = 1; d <= B && d <= i; d++)
            x[i] -= f[i * (B + 1) + d] * x[i - d];
    for (int i = 0; i < n; i++)
        x[i] *= f[i * (B + 1)];
    for (int i = n - 2; i >= 0; i--)
        for (int d = 1; d <= B && i + d < n; d++)
            x[i] -= f[(i + d) * (B + 1) + d] * x[i + d];
}

// s <- (a + b Lf) s for every mode of the three components (Lf with its no-slip wall rows).
__kernel void applyHelmholtz(__global double2* restrict su, __global double2* restrict sv, __global double2* restrict sw,
                             __global const double* restrict kappa2, double a, double b) {
    const double bh2 = b * INV_H * INV_H;
    for (int item = get_global_id(0); item < 3 * MODES; item += get_global_size(0)) {
        const int c = item / MODES, m = item % MODES;
        const int len = (c == 2 ? NZ - 1 : NZ);
        __global double2* s = (c == 0 ? su : c == 1 ? sv : sw) + m;
        const double diagonal = a - b * kappa2[m];
        const double wallGhost = (c == 2 ? 0.0 : -1.0);
        double2 below = wallGhost * s[0];
        for (int k = 0; k < len; k++) {
            const double2 here = s[k * MODES], above = (k + 1 < len ? s[(k + 1) * MODES] : wallGhost * here);
            s[k * MODES] = diagonal * here + bh2 * (above - 2.0 * here + below);
            below = here;
        }
    }
}

// The exact (alpha - beta Lf) u + G p = r, D u = 0 solve of every mode, in place (the core's ModeStokesSolver::solve).
__kernel void solveStokesModes(__global double2* restrict su, __global double2* restrict sv, __global double2* restrict sw,
                               __global const double* restrict kappa2, __global const double2* restrict symbolA, __global const double2* restrict symbolB,
                               __global const double* restrict horizontal, __global const double* restrict vertical) {
    for (int m = get_global_id(0); m < MODES; m += get_global_size(0)) {
        double2 ru[NZ], rv[NZ], rs[NZ], rt[NZ], rw[NZ];
        for (int k = 0; k < NZ; k++) {
            ru[k] = su[k * MODES + m];
            rv[k] = sv[k * MODES + m];
        }
        for (int k = 0; k < NZ - 1; k++)
            rw[k] = sw[k * MODES + m];
        __global const double* fh = horizontal + m * NZ * 2;
        const double k2 = kappa2[m];
        if (k2 == 0.0) {
            bandedSolve(fh, NZ, 1, ru);
            bandedSolve(fh, NZ, 1, rv);
            for (int k = 0; k < NZ; k++) {
                su[k * MODES + m] = ru[k];
                sv[k * MODES + m] = rv[k];
            }
            for (int k = 0; k < NZ - 1; k++)
                sw[k * MODES + m] = (double2) (0.0, 0.0);
            continue;
        }
        const double2 a = symbolA[m], b = symbolB[m], ca = conjugate(a), cb = conjugate(b);
        for (int k = 0; k < NZ; k++) {
            rs[k] = cmul(a, ru[k]) + cmul(b, rv[k]);
            rt[k] = cmul(-cb, ru[k]) + cmul(ca, rv[k]);
        }
        for (int k = 0; k < NZ - 1; k++)
            rw[k] = k2 * rw[k] - INV_H * (rs[k] - rs[k + 1]);
        bandedSolve(vertical + m * (NZ - 1) * 3, NZ - 1, 2, rw);
        bandedSolve(fh, NZ, 1, rt);
        const double inv = 1.0 / k2;
        for (int k = 0; k < NZ; k++) {
            const double2 above = (k < NZ - 1 ? rw[k] : (double2) (0.0, 0.0)), below = (k > 0 ? rw[k - 1] : (double2) (0.0, 0.0));
            const double2 s = -INV_H * (above - below);
            su[k * MODES + m] = inv * (cmul(ca, s) - cmul(b, rt[k]));
            sv[k * MODES + m] = inv * (cmul(cb, s) + cmul(a, rt[k]));
        }
        for (int k = 0; k < NZ - 1; k++)
            sw[k * MODES + m] = rw[k];
    }
}

// p <- (-Lc)^+ rhs mode by mode, the mean pressure removed (the core's PressureProjection::solveNegatedPoisson).
__kernel void solvePressureModes(__global double2* restrict sp, __global const double* restrict factors) {
    for (int m = get_global_id(0); m < MODES; m += get_global_size(0)) {
        double2 x[NZ];
        for (int k = 0; k < NZ; k++)
            x[k] = sp[k * MODES + m];
        bandedSolve(factors + m * NZ * 2, NZ, 1, x);
        if (m == 0) {
            double2 mean = (double2) (0.0, 0.0);
            for (int k = 0; k < NZ; k++)
                mean += x[k];
            mean /= (double) NZ;
            for (int k = 0; k < NZ; k++)
                x[k] -= mean;
        }
        for (int k = 0; k < NZ; k++)
            sp[k * MODES + m] = x[k];
    }
}
