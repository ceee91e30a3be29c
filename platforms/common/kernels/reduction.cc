// Fixed-order reductions of a kernel's work-group partial sums. A kernel that produces a sum writes one partial per
// work group (its threads' values added in a fixed tree); every group of the kernel that consumes it adds the
// partials again in the same fixed order, so each group gets the same bits and no kernel waits on another group
// (OpenMM's common dialect has no grid-wide barrier). NUM_PARTIALS: the producing kernels' number of groups.

// The sum over the work group of value (LOCAL_SIZE a power of two); every thread gets it.
DEVICE double groupSum(double value, LOCAL double* scratch) {
    scratch[LOCAL_ID] = value;
    SYNC_THREADS;
    for (int stride = LOCAL_SIZE / 2; stride > 0; stride /= 2) {
        if (LOCAL_ID < stride)
            scratch[LOCAL_ID] += scratch[LOCAL_ID + stride];
        SYNC_THREADS;
    }
    const double total = scratch[0];
    SYNC_THREADS;
    return total;
}

DEVICE double groupMax(double value, LOCAL double* scratch) {
    scratch[LOCAL_ID] = value;
    SYNC_THREADS;
    for (int stride = LOCAL_SIZE / 2; stride > 0; stride /= 2) {
        if (LOCAL_ID < stride)
            scratch[LOCAL_ID] = fmax(scratch[LOCAL_ID], scratch[LOCAL_ID + stride]);
        SYNC_THREADS;
    }
    const double total = scratch[0];
    SYNC_THREADS;
    return total;
}

// The total of quantity q of the producing kernel's partials (laid out q * NUM_PARTIALS + group).
DEVICE double partialsSum(GLOBAL const double* RESTRICT partials, int q, LOCAL double* scratch) {
    double sum = 0.0;
    for (int g = LOCAL_ID; g < NUM_PARTIALS; g += LOCAL_SIZE)
        sum += partials[q * NUM_PARTIALS + g];
    return groupSum(sum, scratch);
}

DEVICE double partialsMax(GLOBAL const double* RESTRICT partials, int q, LOCAL double* scratch) {
    double m = 0.0;
    for (int g = LOCAL_ID; g < NUM_PARTIALS; g += LOCAL_SIZE)
        m = fmax(m, partials[q * NUM_PARTIALS + g]);
    return groupMax(m, scratch);
}

// The fixed-point scale for spreading values whose sum at any face is at most bound: a power of two that keeps the sum
// below 2^62, so every share keeps some 50 significant bits; 0 marks a bound that is not finite (the field becomes NaN).
DEVICE double fixedPointScale(double bound) {
    if (bound == 0.0)
        return 1.0;
    return isfinite(bound) ? ldexp(1.0, 62 - (ilogb(bound) + 1)) : 0.0;
}
