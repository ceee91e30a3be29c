// The particles' passes of the step (slots.cc): the inertial splitting's kick and drift, the overdamped step's
// passes, the probe, the velocities drawn at a switch of scheme.

// The end of a step for a coupled slot: X = from + h v, the velocity v, both in OpenMM's precision, checked finite and
// inside the channel.
DEVICE void moveSlot(GLOBAL real4* RESTRICT posq, GLOBAL real4* RESTRICT posqCorrection, GLOBAL mixed4* RESTRICT velm, int slot,
                     GLOBAL const double* RESTRICT from, const double* v, double h, GLOBAL int* RESTRICT report) {
    double r[3];
    for (int c = 0; c < 3; c++) {
        r[c] = from[3 * slot + c] + v[c] * h;
        if (!isfinite(r[c]) || !isfinite(v[c]))
            raise(report, FLAG_NOT_FINITE_AT_END);
    }
    if (!insideChannel(r[0], r[1], r[2]))
        raise(report, FLAG_OUTSIDE_AT_END);
    storePosition(posq, posqCorrection, slot, r);
    mixed4 vm = velm[slot];
    vm.x = (mixed) v[0];
    vm.y = (mixed) v[1];
    vm.z = (mixed) v[2];
    velm[slot] = vm;
}

// The field the step leaves (the fluid or the quasi-steady flow) checked finite.
DEVICE void checkFieldFinite(GLOBAL const double* RESTRICT field, GLOBAL int* RESTRICT report) {
    for (int f = GLOBAL_ID; f < FACES; f += GLOBAL_SIZE)
        if (!isfinite(field[f])) {
            raise(report, FLAG_FLUID_NOT_FINITE);
            break;
        }
}

// B, then A to the midpoint: v' = v + dt F/m, X_mid = X + dt/2 v', v'/2 into the step-averaged velocity; the kernels
// located at X_mid; checks at the start and the midpoint.
KERNEL void kickToMidpoint(GLOBAL const real4* RESTRICT posq, GLOBAL const real4* RESTRICT posqCorrection, GLOBAL const mixed4* RESTRICT velm,
                           GLOBAL const mm_long* RESTRICT force, GLOBAL const int* RESTRICT atomIndex, GLOBAL const double* RESTRICT inverseMass, double dt,
                           GLOBAL double* RESTRICT kicked, GLOBAL double* RESTRICT located, GLOBAL double* RESTRICT averaged, GLOBAL real4* RESTRICT savedPosq,
                           GLOBAL real4* RESTRICT savedCorrection, GLOBAL mixed4* RESTRICT savedVelm, GLOBAL int* RESTRICT stencilIndex,
                           GLOBAL double* RESTRICT stencilWeight, GLOBAL int* RESTRICT stencilCount, GLOBAL double* RESTRICT squaredSums,
                           GLOBAL int* RESTRICT report) {
    for (int slot = GLOBAL_ID; slot < PADDED_ATOMS; slot += GLOBAL_SIZE) {
        if (slot < NUM_ATOMS)
            saveSlot(slot, posq, posqCorrection, velm, savedPosq, savedCorrection, savedVelm);
        if (!coupledSlot(slot, atomIndex, inverseMass)) {
            for (int c = 0; c < 3; c++)
                kicked[3 * slot + c] = located[3 * slot + c] = 0.0;
            emptyStencil(slot, stencilIndex, stencilWeight, stencilCount, squaredSums);
            continue;
        }
        const int atom = atomIndex[slot];
        const double invm = inverseMass[atom];
        double r[3], mid[3];
        positionOf(posq, posqCorrection, slot, r);
        const double v0[3] = {velm[slot].x, velm[slot].y, velm[slot].z};
        if (!insideChannel(r[0], r[1], r[2]))
            raise(report, FLAG_OUTSIDE_AT_START);
        for (int c = 0; c < 3; c++) {
            const double F = (double) force[slot + c * PADDED_ATOMS] / (double) 0x100000000;
            if (!isfinite(r[c]) || !isfinite(v0[c]))
                raise(report, FLAG_NOT_FINITE_AT_START);
            if (force[slot + c * PADDED_ATOMS] == (mm_long) 0x8000000000000000 || force[slot + c * PADDED_ATOMS] == (mm_long) 0x7FFFFFFFFFFFFFFF)
                raise(report, FLAG_FORCE_SATURATED);
            const double v = v0[c] + F * (dt * invm);
            kicked[3 * slot + c] = v;
            averaged[3 * atom + c] = v * 0.5;
            mid[c] = r[c] + v * (0.5 * dt);
            located[3 * slot + c] = mid[c];
        }
        if (!insideChannel(mid[0], mid[1], mid[2]))
            raise(report, FLAG_OUTSIDE_AT_MIDPOINT);
        locateSlot(mid[0], mid[1], mid[2], slot, stencilIndex, stencilWeight, stencilCount, squaredSums);
    }
}

// The second A: v = v', X = X_mid + dt/2 v', v'/2 into the step-averaged velocity, checked inside the channel and
// finite, unless the exchange's solve did not end converged (the step is then continued or refused); and the fluid
// the step leaves checked finite.
KERNEL void driftToEnd(GLOBAL real4* RESTRICT posq, GLOBAL real4* RESTRICT posqCorrection, GLOBAL mixed4* RESTRICT velm, GLOBAL const int* RESTRICT atomIndex,
                       GLOBAL const double* RESTRICT inverseMass, double dt, GLOBAL const double* RESTRICT kicked, GLOBAL const double* RESTRICT located,
                       GLOBAL double* RESTRICT averaged, GLOBAL const int* RESTRICT solveState, int solved, GLOBAL const double* RESTRICT fluid,
                       GLOBAL int* RESTRICT report) {
    if (solved && solveState[0] != SELM_CG_CONVERGED)
        return;
    for (int slot = GLOBAL_ID; slot < PADDED_ATOMS; slot += GLOBAL_SIZE) {
        if (!coupledSlot(slot, atomIndex, inverseMass))
            continue;
        const int atom = atomIndex[slot];
        double v[3];
        for (int c = 0; c < 3; c++) {
            v[c] = kicked[3 * slot + c];
            averaged[3 * atom + c] += v[c] * 0.5;
        }
        moveSlot(posq, posqCorrection, velm, slot, located, v, 0.5 * dt, report);
    }
    checkFieldFinite(fluid, report);
}

// The kernels located at the positions (checked inside the channel, raising `flag`), kept in located; with forces, the
// force on each coupled slot kept and the positions and velocities checked finite (the overdamped step's start, checked
// as the host checks every scheme's start).
KERNEL void locateAtPositions(GLOBAL const real4* RESTRICT posq, GLOBAL const real4* RESTRICT posqCorrection, GLOBAL const mixed4* RESTRICT velm,
                              GLOBAL const mm_long* RESTRICT force, int keepForces, GLOBAL const int* RESTRICT atomIndex, GLOBAL const double* RESTRICT inverseMass, GLOBAL double* RESTRICT located,
                              GLOBAL double* RESTRICT startForces, GLOBAL int* RESTRICT stencilIndex, GLOBAL double* RESTRICT stencilWeight,
                              GLOBAL int* RESTRICT stencilCount, GLOBAL double* RESTRICT squaredSums, GLOBAL int* RESTRICT report, int flag) {
    for (int slot = GLOBAL_ID; slot < PADDED_ATOMS; slot += GLOBAL_SIZE) {
        if (!coupledSlot(slot, atomIndex, inverseMass)) {
            for (int c = 0; c < 3; c++)
                located[3 * slot + c] = startForces[3 * slot + c] = 0.0;
            emptyStencil(slot, stencilIndex, stencilWeight, stencilCount, squaredSums);
            continue;
        }
        double r[3];
        positionOf(posq, posqCorrection, slot, r);
        if (!insideChannel(r[0], r[1], r[2]))
            raise(report, flag);
        const double v[3] = {velm[slot].x, velm[slot].y, velm[slot].z};
        for (int c = 0; c < 3; c++) {
            located[3 * slot + c] = r[c];
            if (keepForces) {
                if (!isfinite(r[c]) || !isfinite(v[c]))
                    raise(report, FLAG_NOT_FINITE_AT_START);
                startForces[3 * slot + c] = (double) force[slot + c * PADDED_ATOMS] / (double) 0x100000000;
                if (force[slot + c * PADDED_ATOMS] == (mm_long) 0x8000000000000000 || force[slot + c * PADDED_ATOMS] == (mm_long) 0x7FFFFFFFFFFFFFFF)
                    raise(report, FLAG_FORCE_SATURATED);
            }
        }
        locateSlot(r[0], r[1], r[2], slot, stencilIndex, stencilWeight, stencilCount, squaredSums);
    }
}

// The random finite difference's direction W (stream DriftDirection, by coupled rank) and the kernels at X +- delta W/2.
KERNEL void locateDriftPair(GLOBAL const int* RESTRICT atomIndex, GLOBAL const double* RESTRICT inverseMass, GLOBAL const int* RESTRICT coupledRank,
                            GLOBAL const double* RESTRICT located, double delta, unsigned int s0, unsigned int s1, unsigned int k0, unsigned int k1,
                            GLOBAL const double* RESTRICT zx, GLOBAL const double* RESTRICT ratio, GLOBAL double* RESTRICT direction,
                            GLOBAL int* RESTRICT plusIndex, GLOBAL double* RESTRICT plusWeight, GLOBAL int* RESTRICT plusCount, GLOBAL double* RESTRICT plusSquares,
                            GLOBAL int* RESTRICT minusIndex, GLOBAL double* RESTRICT minusWeight, GLOBAL int* RESTRICT minusCount,
                            GLOBAL double* RESTRICT minusSquares) {
    for (int slot = GLOBAL_ID; slot < PADDED_ATOMS; slot += GLOBAL_SIZE) {
        if (!coupledSlot(slot, atomIndex, inverseMass)) {
            for (int c = 0; c < 3; c++)
                direction[3 * slot + c] = 0.0;
            emptyStencil(slot, plusIndex, plusWeight, plusCount, plusSquares);
            emptyStencil(slot, minusIndex, minusWeight, minusCount, minusSquares);
            continue;
        }
        const int rank = coupledRank[atomIndex[slot]];
        double plus[3], minus[3];
        for (int c = 0; c < 3; c++) {
            const double w = selmNormal((unsigned int) (3 * rank + c), STREAM_DRIFT_DIRECTION, s0, s1, k0, k1, zx, ratio);
            direction[3 * slot + c] = w;
            plus[c] = located[3 * slot + c] + w * (0.5 * delta);
            minus[c] = located[3 * slot + c] - w * (0.5 * delta);
        }
        locateSlot(plus[0], plus[1], plus[2], slot, plusIndex, plusWeight, plusCount, plusSquares);
        locateSlot(minus[0], minus[1], minus[2], slot, minusIndex, minusWeight, minusCount, minusSquares);
    }
}

// velocities += scale (Gamma(X + delta W/2) - Gamma(X - delta W/2)) driftFlow.
KERNEL void addDriftDifference(GLOBAL const double* RESTRICT driftFlow, double scale, GLOBAL const int* RESTRICT atomIndex, GLOBAL const double* RESTRICT inverseMass,
                               GLOBAL const int* RESTRICT plusIndex, GLOBAL const double* RESTRICT plusWeight, GLOBAL const int* RESTRICT plusCount,
                               GLOBAL const int* RESTRICT minusIndex, GLOBAL const double* RESTRICT minusWeight, GLOBAL const int* RESTRICT minusCount,
                               GLOBAL double* RESTRICT velocities) {
    for (int slot = GLOBAL_ID; slot < PADDED_ATOMS; slot += GLOBAL_SIZE) {
        if (!coupledSlot(slot, atomIndex, inverseMass))
            continue;
        for (int c = 0; c < 3; c++) {
            velocities[3 * slot + c] += gatherComponent(driftFlow, driftFlow, 0, slot, c, plusIndex, plusWeight, plusCount) * scale;
            velocities[3 * slot + c] -= gatherComponent(driftFlow, driftFlow, 0, slot, c, minusIndex, minusWeight, minusCount) * scale;
        }
    }
}

// The overdamped step's move: X = X_start + dt velocities, the velocities (and the step-averaged ones) the velocities.
KERNEL void moveWithVelocities(GLOBAL real4* RESTRICT posq, GLOBAL real4* RESTRICT posqCorrection, GLOBAL mixed4* RESTRICT velm,
                               GLOBAL const int* RESTRICT atomIndex, GLOBAL const double* RESTRICT inverseMass, double dt, GLOBAL const double* RESTRICT located,
                               GLOBAL const double* RESTRICT velocities, GLOBAL double* RESTRICT averaged, GLOBAL real4* RESTRICT savedPosq,
                               GLOBAL real4* RESTRICT savedCorrection, GLOBAL mixed4* RESTRICT savedVelm, GLOBAL const double* RESTRICT flow,
                               GLOBAL int* RESTRICT report) {
    for (int slot = GLOBAL_ID; slot < PADDED_ATOMS; slot += GLOBAL_SIZE) {
        if (slot < NUM_ATOMS)
            saveSlot(slot, posq, posqCorrection, velm, savedPosq, savedCorrection, savedVelm);
        if (!coupledSlot(slot, atomIndex, inverseMass))
            continue;
        const int atom = atomIndex[slot];
        double v[3];
        for (int c = 0; c < 3; c++) {
            v[c] = velocities[3 * slot + c];
            averaged[3 * atom + c] = v[c];
        }
        moveSlot(posq, posqCorrection, velm, slot, located, v, dt, report);
    }
    checkFieldFinite(flow, report);
}

// The coupled slots' velocities from Maxwell-Boltzmann, sqrt(kT/m) xi (stream InitialVelocities, by coupled rank).
KERNEL void drawVelocities(GLOBAL mixed4* RESTRICT velm, GLOBAL const int* RESTRICT atomIndex, GLOBAL const double* RESTRICT inverseMass,
                           GLOBAL const int* RESTRICT coupledRank, double kT, unsigned int s0, unsigned int s1, unsigned int k0, unsigned int k1,
                           GLOBAL const double* RESTRICT zx, GLOBAL const double* RESTRICT ratio) {
    for (int slot = GLOBAL_ID; slot < NUM_ATOMS; slot += GLOBAL_SIZE) {
        if (!coupledSlot(slot, atomIndex, inverseMass))
            continue;
        const int atom = atomIndex[slot], rank = coupledRank[atom];
        const double sigma = sqrt(kT * inverseMass[atom]);
        mixed4 vm = velm[slot];
        vm.x = (mixed) (selmNormal((unsigned int) (3 * rank), STREAM_INITIAL_VELOCITIES, s0, s1, k0, k1, zx, ratio) * sigma);
        vm.y = (mixed) (selmNormal((unsigned int) (3 * rank + 1), STREAM_INITIAL_VELOCITIES, s0, s1, k0, k1, zx, ratio) * sigma);
        vm.z = (mixed) (selmNormal((unsigned int) (3 * rank + 2), STREAM_INITIAL_VELOCITIES, s0, s1, k0, k1, zx, ratio) * sigma);
        velm[slot] = vm;
    }
}

// out_atom = Gamma flow + slip F_atom for the coupled particles (forces by atom), 0 for the others: the steady probe.
KERNEL void interpolateProbe(GLOBAL const double* RESTRICT flow, GLOBAL const double* RESTRICT forcesByAtom, double slip, GLOBAL const int* RESTRICT atomIndex,
                             GLOBAL const double* RESTRICT inverseMass, GLOBAL const double* RESTRICT inverseDrag, GLOBAL const int* RESTRICT stencilIndex,
                             GLOBAL const double* RESTRICT stencilWeight, GLOBAL const int* RESTRICT stencilCount, GLOBAL double* RESTRICT outByAtom) {
    for (int slot = GLOBAL_ID; slot < NUM_ATOMS; slot += GLOBAL_SIZE) {
        const int atom = atomIndex[slot];
        const int coupled = coupledSlot(slot, atomIndex, inverseMass);
        const double particleSlip = slip * inverseDrag[atom];
        for (int c = 0; c < 3; c++)
            outByAtom[3 * atom + c] =
                coupled ? gatherComponent(flow, flow, 0, slot, c, stencilIndex, stencilWeight, stencilCount) + forcesByAtom[3 * atom + c] * particleSlip : 0.0;
    }
}
