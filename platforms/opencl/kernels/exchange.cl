// The particles' side of the step (the core's ChannelDynamics::stepInertial and the midpoint exchange's
// conjugate gradients, DragExchange.cpp) on OpenMM's arrays: posq and velm by slot (OpenMM's atom order),
// forces in OpenMM's fixed-point buffer. posq (real4) and velm (mixed4) are in OpenMM's Precision: float4 and
// float4 in single, float4 (plus the float4 posqCorrection, as OpenMM's integrators keep it) and double4 in mixed,
// double4 in double; everything computed from them here is double. Per-slot vectors hold 3 numbers a slot and are
// 0 on uncoupled slots (mass 0: velm.w = 0). flags[0] collects errors (bits below), flags[1] the original index of a particle concerned.

#define OUTSIDE_AT_START 1
#define OUTSIDE_AT_MIDPOINT 2
#define OUTSIDE_AT_END 4
#define NOT_FINITE 8

void raise(__global int* flags, int bit, int atom) {
    atomic_or(&flags[0], bit);
    atomic_xchg(&flags[1], atom);
}

int insideChannel(double z) { return z > 0.0 && z < CHANNEL_HEIGHT; }

// B, then A to the midpoint: v' = v + dt F/m, X_mid = X + dt/2 v'; stride of v' into the step-averaged velocity.
// In mixed precision a position is posq + posqCorrection (OpenMM's integration kernels); otherwise posqCorrection is
// posq and is not read.
double3 positionOf(__global const real4* posq, __global const real4* posqCorrection, int p) {
    const real4 r = posq[p];
#ifdef USE_MIXED_PRECISION
    const real4 c = posqCorrection[p];
    return (double3) ((double) r.x + (double) c.x, (double) r.y + (double) c.y, (double) r.z + (double) c.z);
#else
    return (double3) ((double) r.x, (double) r.y, (double) r.z);
#endif
}

__kernel void kickToMidpoint(__global const real4* posq, __global const real4* posqCorrection, __global const mixed4* restrict velm, __global const long* restrict force,
                             int paddedNumAtoms, double dt, __global const int* restrict atomIndex, __global double* restrict midpoint,
                             __global double* restrict velocity, __global double* restrict averaged, __global int* restrict flags) {
    for (int p = get_global_id(0); p < PADDED_SLOTS; p += get_global_size(0)) {
        const int coupled = (p < NUM_ATOMS && velm[p].w != 0);
        if (!coupled) {
            for (int c = 0; c < 3; c++)
                midpoint[3 * p + c] = velocity[3 * p + c] = 0.0;
            continue;
        }
        const double invm = velm[p].w;
        const double3 position = positionOf(posq, posqCorrection, p);
        const double r[3] = {position.x, position.y, position.z};
        const double v0[3] = {velm[p].x, velm[p].y, velm[p].z};
        if (!insideChannel(r[2]))
            raise(flags, OUTSIDE_AT_START, atomIndex[p]);
        for (int c = 0; c < 3; c++) {
            const double F = (double) force[p + c * paddedNumAtoms] / (double) 0x100000000;
            const double v = v0[c] + F * (dt * invm);
            velocity[3 * p + c] = v;
            averaged[3 * atomIndex[p] + c] = v * 0.5;
            midpoint[3 * p + c] = r[c] + v * (0.5 * dt);
            if (!isfinite(r[c]) || !isfinite(v0[c]))
                raise(flags, NOT_FINITE, atomIndex[p]);
        }
        if (!insideChannel(midpoint[3 * p + 2]))
            raise(flags, OUTSIDE_AT_MIDPOINT, atomIndex[p]);
    }
}

// b = -x (v - Gamma u) + sqrt(2 kT x) xi: the Euler-Maruyama impulse, the midpoint exchange's right-hand side.
__kernel void exchangeRightHandSide(__global const double* restrict velocity, __global const double* restrict slip, double x, double noiseAmplitude,
                                    __global const double* restrict normals, __global const int* restrict atomIndex,
                                    __global const int* restrict coupledRank, __global const mixed4* restrict velm, __global double* restrict b) {
    for (int p = get_global_id(0); p < PADDED_SLOTS; p += get_global_size(0))
        for (int c = 0; c < 3; c++) {
            const int coupled = (p < NUM_ATOMS && velm[p].w != 0);
            double value = coupled ? (velocity[3 * p + c] - slip[3 * p + c]) * (-x) : 0.0;
            if (coupled && noiseAmplitude != 0.0)
                value += normals[3 * coupledRank[atomIndex[p]] + c] * noiseAmplitude;
            b[3 * p + c] = value;
        }
}

double dot3(__global const double* a, __global const double* b, int p) {
    return a[3 * p] * b[3 * p] + a[3 * p + 1] * b[3 * p + 1] + a[3 * p + 2] * b[3 * p + 2];
}

// The Jacobi diagonal 1 + c (1/m + (2/3) sum w^2 / (rho h^3)) (the core's ImpulseSolver::jacobiDiagonal) and the
// start of the iteration: r = b, z = r / diagonal, d = z; terms (r.z, b.b) per slot.
__kernel void startConjugateGradients(__global const double* restrict b, __global const mixed4* restrict velm, double c, double density,
                                      __global const double* restrict squaredWeightSums, __global double* restrict diagonal,
                                      __global double* restrict residual, __global double* restrict precond, __global double* restrict direction,
                                      __global double* restrict solution, __global double* restrict terms) {
    for (int p = get_global_id(0); p < PADDED_SLOTS; p += get_global_size(0)) {
        const int coupled = (p < NUM_ATOMS && velm[p].w != 0);
        const double invm = coupled ? velm[p].w : 0.0;
        for (int k = 0; k < 3; k++) {
            diagonal[3 * p + k] = coupled ? 1.0 + c * (invm + (2.0 / 3.0) * squaredWeightSums[3 * p + k] / (density * CELL_VOLUME)) : 1.0;
            residual[3 * p + k] = b[3 * p + k];
            solution[3 * p + k] = 0.0;
            precond[3 * p + k] = residual[3 * p + k] / diagonal[3 * p + k];
            direction[3 * p + k] = precond[3 * p + k];
        }
        terms[2 * p] = dot3(residual, precond, p);
        terms[2 * p + 1] = dot3(b, b, p);
    }
}

// product = d + c (d/m + Gamma P Lambda d / rho), from the interpolated share; terms (d.product, 0).
__kernel void exchangeProduct(__global const double* restrict direction, __global const double* restrict interpolated, __global const mixed4* restrict velm,
                              double c, double inverseDensity, __global double* restrict product, __global double* restrict terms) {
    for (int p = get_global_id(0); p < PADDED_SLOTS; p += get_global_size(0)) {
        const double invm = (p < NUM_ATOMS ? velm[p].w : 0.0);
        for (int k = 0; k < 3; k++) {
            const double w = direction[3 * p + k] * invm + interpolated[3 * p + k] * inverseDensity;
            product[3 * p + k] = direction[3 * p + k] + w * c;
        }
        terms[2 * p] = dot3(direction, product, p);
        terms[2 * p + 1] = 0.0;
    }
}

// x += alpha d, r -= alpha product, z = r / diagonal; terms (r.r, r.z).
__kernel void conjugateGradientStep(double alpha, __global const double* restrict direction, __global const double* restrict product,
                                    __global const double* restrict diagonal, __global double* restrict solution, __global double* restrict residual,
                                    __global double* restrict precond, __global double* restrict terms) {
    for (int p = get_global_id(0); p < PADDED_SLOTS; p += get_global_size(0)) {
        for (int k = 0; k < 3; k++) {
            solution[3 * p + k] += direction[3 * p + k] * alpha;
            residual[3 * p + k] -= product[3 * p + k] * alpha;
            precond[3 * p + k] = residual[3 * p + k] / diagonal[3 * p + k];
        }
        terms[2 * p] = dot3(residual, residual, p);
        terms[2 * p + 1] = dot3(residual, precond, p);
    }
}

__kernel void conjugateDirection(double beta, __global const double* restrict precond, __global double* restrict direction) {
    for (int i = get_global_id(0); i < 3 * PADDED_SLOTS; i += get_global_size(0))
        direction[i] = precond[i] + direction[i] * beta;
}

// sums[0..1] <- the two columns of terms summed over the slots, in a fixed order (one work-group).
__kernel void sumTerms(__global const double* restrict terms, __global double* restrict sums, __local double* restrict partial) {
    for (int column = 0; column < 2; column++) {
        double s = 0.0;
        for (int p = get_local_id(0); p < PADDED_SLOTS; p += get_local_size(0))
            s += terms[2 * p + column];
        partial[get_local_id(0)] = s;
        barrier(CLK_LOCAL_MEM_FENCE);
        for (int stride = get_local_size(0) / 2; stride > 0; stride /= 2) {
            if (get_local_id(0) < stride)
                partial[get_local_id(0)] += partial[get_local_id(0) + stride];
            barrier(CLK_LOCAL_MEM_FENCE);
        }
        if (get_local_id(0) == 0)
            sums[column] = partial[0];
        barrier(CLK_LOCAL_MEM_FENCE);
    }
}

// v += dp / m.
__kernel void applyImpulse(__global const double* restrict impulse, __global const mixed4* restrict velm, __global double* restrict velocity) {
    for (int p = get_global_id(0); p < NUM_ATOMS; p += get_global_size(0))
        if (velm[p].w != 0)
            for (int k = 0; k < 3; k++)
                velocity[3 * p + k] += impulse[3 * p + k] * velm[p].w;
}

// A to the end of the step: X = X_mid + dt/2 v, the kept velocity v into OpenMM's arrays.
__kernel void driftToEnd(__global real4* posq, __global real4* posqCorrection, __global mixed4* restrict velm, double dt, __global const int* restrict atomIndex,
                         __global const double* restrict midpoint, __global const double* restrict velocity, __global double* restrict averaged,
                         __global int* restrict flags) {
    for (int p = get_global_id(0); p < NUM_ATOMS; p += get_global_size(0)) {
        if (velm[p].w == 0)
            continue;
        real4 r = posq[p];
        mixed4 v = velm[p];
        const double vn[3] = {velocity[3 * p], velocity[3 * p + 1], velocity[3 * p + 2]};
        const double x[3] = {midpoint[3 * p] + vn[0] * (0.5 * dt), midpoint[3 * p + 1] + vn[1] * (0.5 * dt), midpoint[3 * p + 2] + vn[2] * (0.5 * dt)};
        // Rounded to OpenMM's precision; in mixed precision the rest goes into posqCorrection (OpenMM's layout).
        r.x = (real) x[0];
        r.y = (real) x[1];
        r.z = (real) x[2];
        v.x = (mixed) vn[0];
        v.y = (mixed) vn[1];
        v.z = (mixed) vn[2];
        posq[p] = r;
        velm[p] = v;
#ifdef USE_MIXED_PRECISION
        posqCorrection[p] = (real4) ((real) (x[0] - (double) r.x), (real) (x[1] - (double) r.y), (real) (x[2] - (double) r.z), (real) 0);
#endif
        for (int c = 0; c < 3; c++) {
            averaged[3 * atomIndex[p] + c] += vn[c] * 0.5;
            if (!isfinite(x[c]) || !isfinite(vn[c]))
                raise(flags, NOT_FINITE, atomIndex[p]);
        }
        if (!insideChannel(x[2]))
            raise(flags, OUTSIDE_AT_END, atomIndex[p]);
    }
}
