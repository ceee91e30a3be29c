// Interpolation and spreading of slot vectors (coupling.cc) as passes of their own: the cold paths (the steady
// probe, the overdamped step, the explicit limit's products).

// The largest |value| of a slot vector over the coupled slots, per work group (NUM_PARTIALS groups).
KERNEL void slotVectorMax(GLOBAL const double* RESTRICT values, GLOBAL double* RESTRICT partials) {
    LOCAL double scratch[BLOCK];
    double m = 0.0;
    for (int i = GLOBAL_ID; i < 3 * PADDED_ATOMS; i += GLOBAL_SIZE)
        m = fmax(m, isfinite(values[i]) ? fabs(values[i]) : INFINITY);
    m = groupMax(m, scratch);
    if (LOCAL_ID == 0)
        partials[GROUP_ID] = m;
}

// accumulator += Lambda (factor values) for a slot vector, with its scale from slotVectorMax's partials (kept in
// scales[scaleIndex] for takeSpread).
KERNEL void spreadSlotVector(GLOBAL const double* RESTRICT values, double factor, GLOBAL const double* RESTRICT partials, GLOBAL const int* RESTRICT index,
                             GLOBAL const double* RESTRICT weight, GLOBAL const int* RESTRICT count, GLOBAL mm_ulong* RESTRICT accumulator,
                             GLOBAL double* RESTRICT scales, int scaleIndex) {
    LOCAL double scratch[BLOCK];
    const double scale = fixedPointScale(NUM_COUPLED * fabs(factor) * partialsMax(partials, 0, scratch) * INV_VOLUME);
    if (GLOBAL_ID == 0)
        scales[scaleIndex] = scale;
    for (int slot = GLOBAL_ID; slot < PADDED_ATOMS; slot += GLOBAL_SIZE)
        for (int c = 0; c < 3; c++)
            if (scale != 0.0 && values[3 * slot + c] != 0.0)
                spreadComponent(factor * values[3 * slot + c], slot, c, scale, index, weight, count, accumulator);
}

// out = (add ? out : 0) + the accumulated shares; the accumulator is cleared for the next spread.
KERNEL void takeSpread(GLOBAL mm_ulong* RESTRICT accumulator, GLOBAL const double* RESTRICT scales, int scaleIndex, int add, GLOBAL double* RESTRICT out) {
    const double scale = scales[scaleIndex];
    for (int f = GLOBAL_ID; f < FACES; f += GLOBAL_SIZE) {
        out[f] = (add ? out[f] : 0.0) + takeShare(accumulator, f, scale);
        accumulator[f] = 0;
    }
}

// out[3 slot + c] = Gamma f (Gamma P f with projected: f + G pressure) at every coupled slot, 0 elsewhere.
KERNEL void interpolateSlots(GLOBAL const double* RESTRICT f, GLOBAL const double* RESTRICT pressure, int projected, GLOBAL const int* RESTRICT index,
                             GLOBAL const double* RESTRICT weight, GLOBAL const int* RESTRICT count, GLOBAL const int* RESTRICT atomIndex,
                             GLOBAL const double* RESTRICT inverseMass, GLOBAL double* RESTRICT out) {
    for (int slot = GLOBAL_ID; slot < PADDED_ATOMS; slot += GLOBAL_SIZE) {
        const int coupled = (slot < NUM_ATOMS && inverseMass[atomIndex[slot]] != 0.0);
        for (int c = 0; c < 3; c++)
            out[3 * slot + c] = coupled ? gatherComponent(f, pressure, projected, slot, c, index, weight, count) : 0.0;
    }
}
