// The drag exchange on the device (the core's DragExchange and ImpulseSolver): the right-hand side, the
// backward-Euler slip sample, the implicit exchanges' conjugate gradients and the impulse's application. The
// iteration is the core's (ConjugateGradients.h) as fused kernels, each one pass over the particles or the grid
// that reduces what it needs from the previous kernel's work-group partials (reduction.cc) and takes the
// iteration's decisions where it runs (selmConjugateGradientStatus), so that a budget of iterations runs without the
// host: a stopped solve makes the later kernels return at once.
//
// Per iteration k (from 1), with d_k = z_{k-1} + beta_k d_{k-1} and Lambda d_k = Lambda z_{k-1} + beta_k Lambda d_{k-1}
// (the spread is linear, so the new direction's spread is the previous one's plus that of z, spread where z is made):
//   combineDirection  f_k = Lambda z_{k-1} + beta_k f_{k-1} from the accumulator, and D f_k   (decides after k-1)
//   (xy transform)    solvePressureModes  phi_k = (-Lc)^+ D f_k     (inverse transform)
//   exchangeProduct   d_k, q_k = A d_k = d_k + c s (s d_k/m + Gamma (f_k + G phi_k)/rho); d.q and max |q|
//   exchangeAdvance   alpha_k, x += alpha d, r -= alpha q, z = r/D (s z spread into the accumulator), r.r, r.z, max |r|;
//                     the fluid share P Lambda dp as sum alpha_k f_k plus G sum alpha_k phi_k
// A = I + c S W S with S = diag(s), the particles' drag scales by atom (dragScale, 1 for equal drags: the core's
// DragExchange.h), so that what is spread is S z and the solution x is S^-1 dp (applyImpulse takes S x).
// solveState: [status, iterations]; solveNorms: [|r|, |b|]; scalars: per iteration k a record of SCALARS doubles.

#define SCALAR_RZ 0     // r.z after iteration k-1 (the start's for k = 1)
#define SCALAR_BETA 1
#define SCALAR_MAX_R 2  // max |r| after iteration k-1
#define SCALAR_SCALE 3  // the fixed-point scale of the accumulator iteration k reads (z_{k-1}'s spread)
#define SCALAR_ALPHA 4
#define SCALARS 5

// A slot's drag scale s (0 on padding, which has no atom).
DEVICE double slotDragScale(int slot, GLOBAL const int* RESTRICT atomIndex, GLOBAL const double* RESTRICT dragScale) {
    return slot < NUM_ATOMS ? dragScale[atomIndex[slot]] : 0.0;
}

// A work-group's share of b.b and max |b| (infinite where b is not finite), which the next kernel reduces.
DEVICE void addToNorms(double b, double* bb, double* maxB) {
    *bb += b * b;
    *maxB = fmax(*maxB, isfinite(b) ? fabs(b) : INFINITY);
}

DEVICE void writeNormPartials(double bb, double maxB, LOCAL double* scratch, GLOBAL double* RESTRICT partials) {
    bb = groupSum(bb, scratch);
    maxB = groupMax(maxB, scratch);
    if (LOCAL_ID == 0) {
        partials[GROUP_ID] = bb;
        partials[NUM_PARTIALS + GROUP_ID] = maxB;
    }
}

// b = -x s (v' - Gamma u) + amplitude xi (stream ParticleImpulse by coupled rank); partials: b.b, max |b|; a component
// beyond IMPULSE_LIMIT (StateChecks::spreadLimit) raises FLAG_IMPULSE_BEYOND_RANGE.
KERNEL void exchangeRightHandSide(GLOBAL const int* RESTRICT atomIndex, GLOBAL const double* RESTRICT inverseMass, GLOBAL const int* RESTRICT coupledRank,
                                  GLOBAL const double* RESTRICT dragScale, GLOBAL const double* RESTRICT kicked, GLOBAL const double* RESTRICT fluid, GLOBAL const int* RESTRICT stencilIndex,
                                  GLOBAL const double* RESTRICT stencilWeight, GLOBAL const int* RESTRICT stencilCount, double x, double amplitude,
                                  unsigned int s0, unsigned int s1, unsigned int k0, unsigned int k1, GLOBAL const double* RESTRICT zx,
                                  GLOBAL const double* RESTRICT ratio, GLOBAL double* RESTRICT rhs, GLOBAL double* RESTRICT partials,
                                  GLOBAL int* RESTRICT report) {
    LOCAL double scratch[BLOCK];
    double bb = 0.0, maxB = 0.0;
    for (int slot = GLOBAL_ID; slot < PADDED_ATOMS; slot += GLOBAL_SIZE) {
        const int coupled = coupledSlot(slot, atomIndex, inverseMass);
        const int rank = coupled ? coupledRank[atomIndex[slot]] : 0;
        const double xs = coupled ? -x * dragScale[atomIndex[slot]] : 0.0;
        for (int c = 0; c < 3; c++) {
            double b = 0.0;
            if (coupled) {
                b = (kicked[3 * slot + c] - gatherComponent(fluid, fluid, 0, slot, c, stencilIndex, stencilWeight, stencilCount)) * xs;
                if (amplitude != 0.0)
                    b += selmNormal((unsigned int) (3 * rank + c), STREAM_PARTICLE_IMPULSE, s0, s1, k0, k1, zx, ratio) * amplitude;
            }
            rhs[3 * slot + c] = b;
            if (!(fabs(b) <= IMPULSE_LIMIT))
                raise(report, FLAG_IMPULSE_BEYOND_RANGE);
            addToNorms(b, &bb, &maxB);
        }
    }
    writeNormPartials(bb, maxB, scratch, partials);
}

// b += x s_i s, s = sqrt(kT/m) xi_p + fluidAmplitude Gamma P xi_f (xi_p: stream SlipParticle by coupled rank; P xi_f =
// white + G phi): the backward-Euler exchange's sample of N(0, kT W); the partials of b redone.
KERNEL void addEquilibriumSlipSample(GLOBAL const int* RESTRICT atomIndex, GLOBAL const double* RESTRICT inverseMass, GLOBAL const int* RESTRICT coupledRank,
                                     GLOBAL const double* RESTRICT dragScale, GLOBAL const double* RESTRICT white, GLOBAL const double* RESTRICT phi, GLOBAL const int* RESTRICT stencilIndex,
                                     GLOBAL const double* RESTRICT stencilWeight, GLOBAL const int* RESTRICT stencilCount, double x, double kT, double fluidAmplitude,
                                     unsigned int s0, unsigned int s1, unsigned int k0, unsigned int k1, GLOBAL const double* RESTRICT zx,
                                     GLOBAL const double* RESTRICT ratio, GLOBAL double* RESTRICT rhs, GLOBAL double* RESTRICT partials) {
    LOCAL double scratch[BLOCK];
    double bb = 0.0, maxB = 0.0;
    for (int slot = GLOBAL_ID; slot < PADDED_ATOMS; slot += GLOBAL_SIZE) {
        const int coupled = coupledSlot(slot, atomIndex, inverseMass);
        for (int c = 0; c < 3; c++) {
            if (coupled) {
                const int atom = atomIndex[slot], rank = coupledRank[atom];
                const double s = selmNormal((unsigned int) (3 * rank + c), STREAM_SLIP_PARTICLE, s0, s1, k0, k1, zx, ratio) * sqrt(kT * inverseMass[atom]) +
                                 gatherComponent(white, phi, 1, slot, c, stencilIndex, stencilWeight, stencilCount) * fluidAmplitude;
                rhs[3 * slot + c] += s * (x * dragScale[atom]);
            }
            const double b = rhs[3 * slot + c];
            addToNorms(b, &bb, &maxB);
        }
    }
    writeNormPartials(bb, maxB, scratch, partials);
}

// The explicit exchange: dp = S b spread into the accumulator, its scale (from b's partials: s <= 1) in
// scalars[SCALAR_SCALE] of record 0, for combineDirection to take and project.
KERNEL void spreadRightHandSide(GLOBAL const double* RESTRICT rhs, GLOBAL const double* RESTRICT rhsPartials, GLOBAL const int* RESTRICT atomIndex,
                                GLOBAL const double* RESTRICT dragScale, GLOBAL const int* RESTRICT stencilIndex,
                                GLOBAL const double* RESTRICT stencilWeight, GLOBAL const int* RESTRICT stencilCount, GLOBAL mm_ulong* RESTRICT accumulator,
                                GLOBAL double* RESTRICT scalars) {
    LOCAL double scratch[BLOCK];
    const double scale = fixedPointScale(NUM_COUPLED * partialsMax(rhsPartials, 1, scratch) * INV_VOLUME);
    if (GLOBAL_ID == 0)
        scalars[SCALAR_SCALE] = scale;
    for (int slot = GLOBAL_ID; slot < PADDED_ATOMS; slot += GLOBAL_SIZE)
        for (int c = 0; c < 3; c++)
            if (scale != 0.0 && rhs[3 * slot + c] != 0.0)
                spreadComponent(rhs[3 * slot + c] * slotDragScale(slot, atomIndex, dragScale), slot, c, scale, stencilIndex, stencilWeight, stencilCount,
                                accumulator);
}

// The start (ConjugateGradients.h: x = 0, r = b, z = M^-1 r, d = z): b.b from the right-hand side's partials (0: dp = 0
// at once, converged after no iteration); the Jacobi diagonal (selmJacobiDiagonal); z spread for the first direction;
// the shares cleared; partials r.z, max |r|.
KERNEL void startSolve(GLOBAL const double* RESTRICT rhs, GLOBAL const double* RESTRICT rhsPartials, GLOBAL const int* RESTRICT atomIndex,
                       GLOBAL const double* RESTRICT inverseMass, GLOBAL const double* RESTRICT dragScale, GLOBAL const double* RESTRICT squaredSums,
                       double c, double density,
                       GLOBAL const int* RESTRICT stencilIndex, GLOBAL const double* RESTRICT stencilWeight, GLOBAL const int* RESTRICT stencilCount,
                       GLOBAL double* RESTRICT diagonal, GLOBAL double* RESTRICT residual, GLOBAL double* RESTRICT precond, GLOBAL double* RESTRICT direction,
                       GLOBAL double* RESTRICT solution, GLOBAL mm_ulong* RESTRICT accumulator, GLOBAL double* RESTRICT shareFaces,
                       GLOBAL double* RESTRICT sharePressure, GLOBAL int* RESTRICT solveState, GLOBAL double* RESTRICT solveNorms,
                       GLOBAL double* RESTRICT scalars, GLOBAL double* RESTRICT partials) {
    LOCAL double scratch[BLOCK];
    const double bb = partialsSum(rhsPartials, 0, scratch), maxB = partialsMax(rhsPartials, 1, scratch);
    const double scale = fixedPointScale(NUM_COUPLED * maxB * INV_VOLUME);
    if (GLOBAL_ID == 0) {
        solveState[0] = (bb == 0.0 ? SELM_CG_CONVERGED : SELM_CG_RUNNING);
        solveState[1] = 0;
        solveNorms[0] = 0.0;
        solveNorms[1] = sqrt(bb);
        scalars[SCALARS + SCALAR_SCALE] = scale;
    }
    double rz = 0.0, maxR = 0.0;
    for (int slot = GLOBAL_ID; slot < PADDED_ATOMS; slot += GLOBAL_SIZE) {
        const int coupled = coupledSlot(slot, atomIndex, inverseMass);
        const double invm = coupled ? inverseMass[atomIndex[slot]] : 0.0, s = coupled ? dragScale[atomIndex[slot]] : 0.0;
        for (int k = 0; k < 3; k++) {
            const int i = 3 * slot + k;
            diagonal[i] = coupled ? selmScaledJacobiDiagonal(c, s, invm, squaredSums[i], density, CELL_VOLUME) : 1.0;
            residual[i] = rhs[i];
            precond[i] = residual[i] / diagonal[i];
            direction[i] = 0.0;
            solution[i] = 0.0;
            rz += residual[i] * precond[i];
            maxR = fmax(maxR, isfinite(residual[i]) ? fabs(residual[i]) : INFINITY);
            if (bb != 0.0 && scale != 0.0 && precond[i] != 0.0)
                spreadComponent(precond[i] * s, slot, k, scale, stencilIndex, stencilWeight, stencilCount, accumulator);
        }
    }
    for (int f = GLOBAL_ID; f < FACES; f += GLOBAL_SIZE)
        shareFaces[f] = 0.0;
    for (int cell = GLOBAL_ID; cell < CELLS; cell += GLOBAL_SIZE)
        sharePressure[cell] = 0.0;
    rz = groupSum(rz, scratch);
    maxR = groupMax(maxR, scratch);
    if (LOCAL_ID == 0) {
        partials[GROUP_ID] = 0.0;
        partials[NUM_PARTIALS + GROUP_ID] = rz;
        partials[2 * NUM_PARTIALS + GROUP_ID] = maxR;
    }
}

// Iteration k's first kernel, over the cells: after iteration k-1 (k > 1) the stopping test, and beta_k; then
// f_k = Lambda z_{k-1} (the accumulator) + beta_k f_{k-1}, and div = D f_k. With k = 0, the explicit exchange's spread
// alone (scale in record 0, no solve). The cell's own faces are written; its neighbours' are made again where read.
KERNEL void combineDirection(int k, double tolerance, int maxIterations, GLOBAL const double* RESTRICT advancePartials, GLOBAL int* RESTRICT solveState,
                             GLOBAL double* RESTRICT solveNorms, GLOBAL double* RESTRICT scalars, GLOBAL const mm_ulong* RESTRICT accumulator,
                             GLOBAL const double* RESTRICT previous, GLOBAL double* RESTRICT current, GLOBAL double* RESTRICT div) {
    // Every thread reaches every barrier (no return before one): group 0 may stop the solve while others run, so each
    // group reads the state once, and the reductions run whether or not their results are used.
    LOCAL double scratch[BLOCK];
    LOCAL int status;
    if (LOCAL_ID == 0)
        status = solveState[0];
    SYNC_THREADS;
    const double rr = partialsSum(advancePartials, 0, scratch), rz = partialsSum(advancePartials, 1, scratch);
    const double maxR = partialsMax(advancePartials, 2, scratch);
    int active = (k == 0 || status == SELM_CG_RUNNING);
    double beta = 0.0;
    if (active && k > 1) {
        const int decision = selmConjugateGradientStatus(sqrt(rr), solveNorms[1], tolerance, k - 1, maxIterations);
        if (decision != SELM_CG_RUNNING) {
            if (GLOBAL_ID == 0) {
                solveState[0] = decision;
                solveState[1] = k - 1;
                solveNorms[0] = sqrt(rr);
            }
            active = 0;
        } else {
            beta = rz / scalars[(k - 1) * SCALARS + SCALAR_RZ];
        }
    }
    if (active && k > 0 && GLOBAL_ID == 0) {
        scalars[k * SCALARS + SCALAR_RZ] = rz;
        scalars[k * SCALARS + SCALAR_BETA] = beta;
        scalars[k * SCALARS + SCALAR_MAX_R] = maxR;
    }
    if (!active)
        return;
    const double scale = scalars[k * SCALARS + SCALAR_SCALE];
    for (int cell = GLOBAL_ID; cell < CELLS; cell += GLOBAL_SIZE) {
        const int z = cell / PLANE, i = (cell / NY) % NX, j = cell % NY;
        const int east = (z * NX + (i + 1) % NX) * NY + j, north = (z * NX + i) * NY + (j + 1) % NY;
#define DIRECTION_SHARE(f) (takeShare(accumulator, (f), scale) + (beta == 0.0 ? 0.0 : beta * previous[f]))
        const double u = DIRECTION_SHARE(U_OFFSET + cell), v = DIRECTION_SHARE(V_OFFSET + cell);
        const double w = (z < NZ - 1 ? DIRECTION_SHARE(W_OFFSET + cell) : 0.0), wBelow = (z > 0 ? DIRECTION_SHARE(W_OFFSET + cell - PLANE) : 0.0);
        current[U_OFFSET + cell] = u;
        current[V_OFFSET + cell] = v;
        if (z < NZ - 1)
            current[W_OFFSET + cell] = w;
        div[cell] = divergenceOf(u, DIRECTION_SHARE(U_OFFSET + east), v, DIRECTION_SHARE(V_OFFSET + north), wBelow, w);
#undef DIRECTION_SHARE
    }
}

// d_k = z_{k-1} + beta_k d_{k-1}; q_k = d_k + c s (s d_k/m + Gamma (f_k + G phi_k)/rho); partials d.q, max |q|.
KERNEL void exchangeProduct(int k, GLOBAL const int* RESTRICT solveState, GLOBAL const double* RESTRICT scalars, GLOBAL const int* RESTRICT atomIndex,
                            GLOBAL const double* RESTRICT inverseMass, GLOBAL const double* RESTRICT dragScale, double c, double inverseDensity, GLOBAL const double* RESTRICT current,
                            GLOBAL const double* RESTRICT phi, GLOBAL const int* RESTRICT stencilIndex, GLOBAL const double* RESTRICT stencilWeight,
                            GLOBAL const int* RESTRICT stencilCount, GLOBAL const double* RESTRICT precond, GLOBAL double* RESTRICT direction,
                            GLOBAL double* RESTRICT product, GLOBAL double* RESTRICT partials) {
    LOCAL double scratch[BLOCK];
    const int active = (solveState[0] == SELM_CG_RUNNING);  // not written while this kernel runs
    const double beta = scalars[k * SCALARS + SCALAR_BETA];
    double dq = 0.0, maxQ = 0.0;
    for (int slot = GLOBAL_ID; active && slot < PADDED_ATOMS; slot += GLOBAL_SIZE) {
        const int coupled = coupledSlot(slot, atomIndex, inverseMass);
        const double invm = coupled ? inverseMass[atomIndex[slot]] : 0.0, s = coupled ? dragScale[atomIndex[slot]] : 0.0;
        for (int i = 0; i < 3; i++) {
            const double d = precond[3 * slot + i] + direction[3 * slot + i] * beta;
            const double shared = coupled ? gatherComponent(current, phi, 1, slot, i, stencilIndex, stencilWeight, stencilCount) : 0.0;
            const double q = d + ((d * s) * invm + shared * inverseDensity) * (c * s);
            direction[3 * slot + i] = d;
            product[3 * slot + i] = q;
            dq += d * q;
            maxQ = fmax(maxQ, isfinite(q) ? fabs(q) : INFINITY);
        }
    }
    dq = groupSum(dq, scratch);
    maxQ = groupMax(maxQ, scratch);
    if (active && LOCAL_ID == 0) {
        partials[GROUP_ID] = dq;
        partials[NUM_PARTIALS + GROUP_ID] = maxQ;
    }
}

// alpha_k = r.z / d.q; x += alpha d, r -= alpha q, z = r/D, spread for the next direction (its scale from
// max |r_{k-1}| + |alpha| max |q| >= max |z_k|); the shares += alpha f_k and alpha phi_k; partials r.r, r.z, max |r|.
KERNEL void exchangeAdvance(int k, GLOBAL const int* RESTRICT solveState, GLOBAL double* RESTRICT scalars, GLOBAL const double* RESTRICT productPartials,
                            GLOBAL const int* RESTRICT atomIndex, GLOBAL const double* RESTRICT dragScale, GLOBAL const double* RESTRICT direction, GLOBAL const double* RESTRICT product, GLOBAL const double* RESTRICT diagonal,
                            GLOBAL double* RESTRICT solution, GLOBAL double* RESTRICT residual, GLOBAL double* RESTRICT precond,
                            GLOBAL const int* RESTRICT stencilIndex, GLOBAL const double* RESTRICT stencilWeight, GLOBAL const int* RESTRICT stencilCount,
                            GLOBAL mm_ulong* RESTRICT accumulator, GLOBAL const double* RESTRICT current, GLOBAL const double* RESTRICT phi,
                            GLOBAL double* RESTRICT shareFaces, GLOBAL double* RESTRICT sharePressure, GLOBAL double* RESTRICT partials) {
    LOCAL double scratch[BLOCK];
    const int active = (solveState[0] == SELM_CG_RUNNING);  // not written while this kernel runs
    const double dq = partialsSum(productPartials, 0, scratch), maxQ = partialsMax(productPartials, 1, scratch);
    const double alpha = scalars[k * SCALARS + SCALAR_RZ] / dq;
    const double scale = fixedPointScale(NUM_COUPLED * (scalars[k * SCALARS + SCALAR_MAX_R] + fabs(alpha) * maxQ) * INV_VOLUME);
    if (active && GLOBAL_ID == 0) {
        scalars[k * SCALARS + SCALAR_ALPHA] = alpha;
        scalars[(k + 1) * SCALARS + SCALAR_SCALE] = scale;
    }
    double rr = 0.0, rz = 0.0, maxR = 0.0;
    for (int slot = GLOBAL_ID; active && slot < PADDED_ATOMS; slot += GLOBAL_SIZE)
        for (int i = 0; i < 3; i++) {
            const int n = 3 * slot + i;
            solution[n] += direction[n] * alpha;
            residual[n] -= product[n] * alpha;
            precond[n] = residual[n] / diagonal[n];
            rr += residual[n] * residual[n];
            rz += residual[n] * precond[n];
            maxR = fmax(maxR, isfinite(residual[n]) ? fabs(residual[n]) : INFINITY);
            if (scale != 0.0 && precond[n] != 0.0)
                spreadComponent(precond[n] * slotDragScale(slot, atomIndex, dragScale), slot, i, scale, stencilIndex, stencilWeight, stencilCount, accumulator);
        }
    for (int f = GLOBAL_ID; active && f < FACES; f += GLOBAL_SIZE)
        shareFaces[f] += alpha * current[f];
    for (int cell = GLOBAL_ID; active && cell < CELLS; cell += GLOBAL_SIZE)
        sharePressure[cell] += alpha * phi[cell];
    rr = groupSum(rr, scratch);
    rz = groupSum(rz, scratch);
    maxR = groupMax(maxR, scratch);
    if (active && LOCAL_ID == 0) {
        partials[GROUP_ID] = rr;
        partials[NUM_PARTIALS + GROUP_ID] = rz;
        partials[2 * NUM_PARTIALS + GROUP_ID] = maxR;
    }
}

// After the solve's budget of iterations (last): its stopping test, and once converged v' += dp/m with dp = S x and
// fluidOut = fluidIn - inverseDensity P Lambda dp (P Lambda dp = shareFaces + G sharePressure); with `solved` 0 the
// explicit exchange's dp = S b and P Lambda dp = shareFaces + G sharePressure. Still running: nothing (the host continues).
KERNEL void applyImpulse(int solved, int last, double tolerance, int maxIterations, GLOBAL const double* RESTRICT advancePartials,
                         GLOBAL int* RESTRICT solveState, GLOBAL double* RESTRICT solveNorms, GLOBAL const double* RESTRICT impulse,
                         GLOBAL const int* RESTRICT atomIndex, GLOBAL const double* RESTRICT inverseMass, GLOBAL const double* RESTRICT dragScale,
                         GLOBAL double* RESTRICT kicked,
                         GLOBAL const double* RESTRICT shareFaces, GLOBAL const double* RESTRICT sharePressure, double inverseDensity,
                         GLOBAL const double* RESTRICT fluidIn, GLOBAL double* RESTRICT fluidOut, GLOBAL mm_ulong* RESTRICT accumulator) {
    // Every thread reaches every barrier: group 0 may end the solve while others run, so each group reads the state once.
    LOCAL double scratch[BLOCK];
    LOCAL int shared;
    if (LOCAL_ID == 0)
        shared = solveState[0];
    SYNC_THREADS;
    const double rr = partialsSum(advancePartials, 0, scratch);
    if (solved) {
        int status = shared;
        if (status == SELM_CG_RUNNING) {
            status = selmConjugateGradientStatus(sqrt(rr), solveNorms[1], tolerance, last, maxIterations);
            if (GLOBAL_ID == 0 && status != SELM_CG_RUNNING) {
                solveState[0] = status;
                solveState[1] = last;
                solveNorms[0] = sqrt(rr);
            }
        }
        if (status == SELM_CG_RUNNING)
            return;
        for (int f = GLOBAL_ID; f < FACES; f += GLOBAL_SIZE)
            accumulator[f] = 0;
        if (status != SELM_CG_CONVERGED)
            return;
    }
    for (int slot = GLOBAL_ID; slot < PADDED_ATOMS; slot += GLOBAL_SIZE)
        if (coupledSlot(slot, atomIndex, inverseMass)) {
            const double scaledInverseMass = dragScale[atomIndex[slot]] * inverseMass[atomIndex[slot]];
            for (int c = 0; c < 3; c++)
                kicked[3 * slot + c] += impulse[3 * slot + c] * scaledInverseMass;
        }
    for (int cell = GLOBAL_ID; cell < CELLS; cell += GLOBAL_SIZE) {
        const int z = cell / PLANE, i = (cell / NY) % NX, j = cell % NY;
        const int im = (i + NX - 1) % NX, jm = (j + NY - 1) % NY;
        const double pc = sharePressure[cell];
        fluidOut[U_OFFSET + cell] = fluidIn[U_OFFSET + cell] - inverseDensity * (shareFaces[U_OFFSET + cell] + INV_H * (pc - sharePressure[(z * NX + im) * NY + j]));
        fluidOut[V_OFFSET + cell] = fluidIn[V_OFFSET + cell] - inverseDensity * (shareFaces[V_OFFSET + cell] + INV_H * (pc - sharePressure[(z * NX + i) * NY + jm]));
        if (z < NZ - 1)
            fluidOut[W_OFFSET + cell] = fluidIn[W_OFFSET + cell] - inverseDensity * (shareFaces[W_OFFSET + cell] + INV_H * (sharePressure[cell + PLANE] - pc));
    }
}

// The slip response W q = q/m + Gamma P Lambda q / rho at the located kernels (the explicit exchange's stability
// limit, by Lanczos on the host): the projected spread in current + G phi.
KERNEL void slipResponse(GLOBAL const double* RESTRICT q, GLOBAL const int* RESTRICT atomIndex, GLOBAL const double* RESTRICT inverseMass, double inverseDensity,
                         GLOBAL const double* RESTRICT current, GLOBAL const double* RESTRICT phi, GLOBAL const int* RESTRICT stencilIndex,
                         GLOBAL const double* RESTRICT stencilWeight, GLOBAL const int* RESTRICT stencilCount, GLOBAL double* RESTRICT out) {
    for (int slot = GLOBAL_ID; slot < PADDED_ATOMS; slot += GLOBAL_SIZE) {
        const int coupled = coupledSlot(slot, atomIndex, inverseMass);
        const double invm = coupled ? inverseMass[atomIndex[slot]] : 0.0;
        for (int c = 0; c < 3; c++)
            out[3 * slot + c] = coupled ? q[3 * slot + c] * invm + gatherComponent(current, phi, 1, slot, c, stencilIndex, stencilWeight, stencilCount) * inverseDensity : 0.0;
    }
}
