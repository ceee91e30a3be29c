// The particles' side of the step on OpenMM's arrays: posq and velm by slot (OpenMM's atom order, reordered by
// OpenMM between steps), forces in its 64-bit fixed-point buffer (x | y | z blocks of PADDED_ATOMS). posq (real4)
// and velm (mixed4) are in OpenMM's Precision (in mixed a position is posq + posqCorrection, as OpenMM's own
// integrators keep it); everything computed from them is double. Per-slot vectors hold 3 numbers a slot and are 0 on
// slots of fixed particles (mass 0) and padding. A check that fails counts in its entry of report (the FLAG_ indices,
// from the host); the host then finds which particle failed and says what the core's checks say (StateChecks).

DEVICE void raise(GLOBAL int* RESTRICT report, int bit) { ATOMIC_ADD(&report[bit], 1); }

DEVICE int coupledSlot(int slot, GLOBAL const int* RESTRICT atomIndex, GLOBAL const double* RESTRICT inverseMass) {
    return slot < NUM_ATOMS && inverseMass[atomIndex[slot]] != 0.0;
}

DEVICE int insideChannel(double x, double y, double z) { return z > 0.0 && z < CHANNEL_HEIGHT && isfinite(x) && isfinite(y); }

DEVICE void positionOf(GLOBAL const real4* RESTRICT posq, GLOBAL const real4* RESTRICT posqCorrection, int slot, double* r) {
    const real4 p = posq[slot];
#ifdef USE_MIXED_PRECISION
    const real4 c = posqCorrection[slot];
    r[0] = (double) p.x + (double) c.x;
    r[1] = (double) p.y + (double) c.y;
    r[2] = (double) p.z + (double) c.z;
#else
    r[0] = (double) p.x;
    r[1] = (double) p.y;
    r[2] = (double) p.z;
#endif
}

DEVICE void storePosition(GLOBAL real4* RESTRICT posq, GLOBAL real4* RESTRICT posqCorrection, int slot, const double* r) {
    real4 p = posq[slot];
    p.x = (real) r[0];
    p.y = (real) r[1];
    p.z = (real) r[2];
    posq[slot] = p;
#ifdef USE_MIXED_PRECISION
    real4 c = posqCorrection[slot];
    c.x = (real) (r[0] - (double) p.x);
    c.y = (real) (r[1] - (double) p.y);
    c.z = (real) (r[2] - (double) p.z);
    posqCorrection[slot] = c;
#endif
}

// The state of the step's start kept, so that a refused step can be undone.
DEVICE void saveSlot(int slot, GLOBAL const real4* RESTRICT posq, GLOBAL const real4* RESTRICT posqCorrection, GLOBAL const mixed4* RESTRICT velm,
                     GLOBAL real4* RESTRICT savedPosq, GLOBAL real4* RESTRICT savedCorrection, GLOBAL mixed4* RESTRICT savedVelm) {
    savedPosq[slot] = posq[slot];
#ifdef USE_MIXED_PRECISION
    savedCorrection[slot] = posqCorrection[slot];
#endif
    savedVelm[slot] = velm[slot];
}
