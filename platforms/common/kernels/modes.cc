// The per-mode solves (the core's ModeStokesSolver and PressureProjection) on spectra of layout.cc. The factors are the
// core's, made on the host: rows [1/d_i, l_i,i-1, ..., l_i,i-b] of b + 1 numbers per row.

DEVICE double2 cmul(double2 a, double2 b) { return make_double2(a.x * b.x - a.y * b.y, a.x * b.y + a.y * b.x); }
DEVICE double2 conjugate(double2 a) { return make_double2(a.x, -a.y); }
DEVICE double2 scaled(double s, double2 a) { return make_double2(s * a.x, s * a.y); }
DEVICE double2 added(double2 a, double2 b) { return make_double2(a.x + b.x, a.y + b.y); }
DEVICE double2 subtracted(double2 a, double2 b) { return make_double2(a.x - b.x, a.y - b.y); }

// In place, x <- A^-1 x for a banded LDL^T factor of n rows and bandwidth B (the core's BandedLDLT::solve).
DEVICE void bandedSolve(GLOBAL const double* RESTRICT f, int n, int B, double2* x) {
    for (int i = 1; i < n; i++)
        for (int d = 1; d <= B && d <= i; d++)
            x[i] = subtracted(x[i], scaled(f[i * (B + 1) + d], x[i - d]));
    for (int i = 0; i < n; i++)
        x[i] = scaled(f[i * (B + 1)], x[i]);
    for (int i = n - 2; i >= 0; i--)
        for (int d = 1; d <= B && i + d < n; d++)
            x[i] = subtracted(x[i], scaled(f[(i + d) * (B + 1) + d], x[i + d]));
}

// s <- (a + b Lf) s along z for one component's column of len levels (the xy part in kappa^2; u, v odd about the
// walls, w zero on the wall faces).
DEVICE void helmholtzColumn(double2* s, int len, int c, double kappa2, double a, double b) {
    const double bh2 = b * INV_H * INV_H, diagonal = a - b * kappa2;
    const double wallGhost = (c == 2 ? 0.0 : -1.0);
    double2 below = scaled(wallGhost, s[0]);
    for (int k = 0; k < len; k++) {
        const double2 here = s[k], above = (k + 1 < len ? s[k + 1] : scaled(wallGhost, here));
        s[k] = added(scaled(diagonal, here), scaled(bh2, subtracted(added(above, below), scaled(2.0, here))));
        below = here;
    }
}

// The spectral thermal forcing's coefficients of one mode and component along z (SpectralThermalForcing: the normals of
// stream FluidForcing from layout (source mode, first normal, kind 0 real, 1 pair, 2 conjugate of the source's pair),
// times scale and the amplitudes), synthesised along z with FFTW's RODFT01 (u, v) or RODFT00 (w) matrix, added to s.
DEVICE void addForcingColumn(double2* s, int len, int c, int m, double scale, GLOBAL const int* RESTRICT layout, GLOBAL const double* RESTRICT amplitude,
                             GLOBAL const double* RESTRICT synthesis, unsigned int s0, unsigned int s1, unsigned int k0, unsigned int k1,
                             GLOBAL const double* RESTRICT zx, GLOBAL const double* RESTRICT ratio) {
    const int source = layout[3 * (c * MODES + m)], first = layout[3 * (c * MODES + m) + 1], kind = layout[3 * (c * MODES + m) + 2];
    GLOBAL const double* amp = amplitude + (c == 0 ? 0 : c == 1 ? MODES * NZ : 2 * MODES * NZ) + source * len;
    GLOBAL const double* S = synthesis + (c == 2 ? NZ * NZ : 0);
    const double halfVariance = sqrt(0.5);
    double2 coefficient[NZ];
    for (int n = 0; n < len; n++) {
        const double a = scale * amp[n];
        if (kind == 0) {
            coefficient[n] = make_double2(a * selmNormal((unsigned int) (first + n), STREAM_FLUID_FORCING, s0, s1, k0, k1, zx, ratio), 0.0);
        } else {
            const double re = halfVariance * selmNormal((unsigned int) (first + 2 * n), STREAM_FLUID_FORCING, s0, s1, k0, k1, zx, ratio);
            const double im = halfVariance * selmNormal((unsigned int) (first + 2 * n + 1), STREAM_FLUID_FORCING, s0, s1, k0, k1, zx, ratio);
            coefficient[n] = make_double2(a * re, kind == 1 ? a * im : -a * im);
        }
    }
    for (int k = 0; k < len; k++) {
        double2 sum = make_double2(0.0, 0.0);
        for (int n = 0; n < len; n++)
            sum = added(sum, scaled(S[k * len + n], coefficient[n]));
        s[k] = added(s[k], sum);
    }
}

// The exact (alpha - beta Lf) u + G p = r, D u = 0 solve of one mode, in place (the core's ModeStokesSolver::solveMode).
DEVICE void stokesMode(double2* ru, double2* rv, double2* rw, int m, GLOBAL const double* RESTRICT kappa2, GLOBAL const double2* RESTRICT symbolA,
                       GLOBAL const double2* RESTRICT symbolB, GLOBAL const double* RESTRICT horizontal, GLOBAL const double* RESTRICT vertical) {
    GLOBAL const double* fh = horizontal + m * NZ * 2;
    const double k2 = kappa2[m];
    if (k2 == 0.0) {
        bandedSolve(fh, NZ, 1, ru);
        bandedSolve(fh, NZ, 1, rv);
        for (int k = 0; k < NZ - 1; k++)
            rw[k] = make_double2(0.0, 0.0);
        return;
    }
    double2 rs[NZ], rt[NZ];
    const double2 a = symbolA[m], b = symbolB[m], ca = conjugate(a), cb = conjugate(b);
    for (int k = 0; k < NZ; k++) {
        rs[k] = added(cmul(a, ru[k]), cmul(b, rv[k]));
        rt[k] = added(cmul(make_double2(-cb.x, -cb.y), ru[k]), cmul(ca, rv[k]));
    }
    for (int k = 0; k < NZ - 1; k++)
        rw[k] = subtracted(scaled(k2, rw[k]), scaled(INV_H, subtracted(rs[k], rs[k + 1])));
    bandedSolve(vertical + m * (NZ - 1) * 3, NZ - 1, 2, rw);
    bandedSolve(fh, NZ, 1, rt);
    const double inv = 1.0 / k2;
    for (int k = 0; k < NZ; k++) {
        const double2 above = (k < NZ - 1 ? rw[k] : make_double2(0.0, 0.0)), below = (k > 0 ? rw[k - 1] : make_double2(0.0, 0.0));
        const double2 s = scaled(-INV_H, subtracted(above, below));
        ru[k] = scaled(inv, subtracted(cmul(ca, s), cmul(b, rt[k])));
        rv[k] = scaled(inv, added(cmul(cb, s), cmul(a, rt[k])));
    }
}

// The wall moments of the mean mode's u and v columns (unnormalised spectra), times scale, into a slot of moments (the
// core's WallShearStress::modeMoments).
DEVICE void meanModeMoments(double2 r[3][NZ], double scale, GLOBAL double* RESTRICT slot) {
    for (int c = 0; c < 2; c++) {
        double lower = 0.0, upper = 0.0;
        for (int k = 0; k < NZ; k++) {
            lower += selmLowerWallLever(k, NZ) * r[c][k].x;
            upper += selmUpperWallLever(k, NZ) * r[c][k].x;
        }
        slot[c] = scale * lower;
        slot[2 + c] = scale * upper;
    }
}

// Every mode of a field's spectra: s <- (a + b Lf) s when helmholtz, += the thermal forcing times forcingScale when it
// is not 0, += flowScale times the flow's forcing column in the mean mode, then the Stokes solve, times normalisation
// (the inverse xy transform's 1/(Nx Ny)). The mean mode's wall moments as it came in and as solved go to the records'
// last two slots where momentsBefore and momentsAfter are not 0.
KERNEL void solveStokesModes(GLOBAL double2* RESTRICT spectrum, GLOBAL const double* RESTRICT kappa2, GLOBAL const double2* RESTRICT symbolA,
                             GLOBAL const double2* RESTRICT symbolB, GLOBAL const double* RESTRICT horizontal, GLOBAL const double* RESTRICT vertical,
                             int helmholtz, double a, double b, double forcingScale, GLOBAL const int* RESTRICT layout, GLOBAL const double* RESTRICT amplitude,
                             GLOBAL const double* RESTRICT synthesis, unsigned int s0, unsigned int s1, unsigned int k0, unsigned int k1,
                             GLOBAL const double* RESTRICT zx, GLOBAL const double* RESTRICT ratio, double flowScale, GLOBAL const double* RESTRICT flow,
                             double momentsBefore, double momentsAfter, GLOBAL double* RESTRICT moments, double normalisation) {
    for (int m = GLOBAL_ID; m < MODES; m += GLOBAL_SIZE) {
        double2 r[3][NZ];
        for (int c = 0; c < 3; c++)
            for (int k = 0; k < columnLength(c); k++)
                r[c][k] = spectrum[spectrumOffset(c) + k * MODES + m];
        if (m == 0 && momentsBefore != 0.0)
            meanModeMoments(r, momentsBefore, moments + 4 * MOMENT_GROUPS);
        for (int c = 0; c < 3; c++) {
            if (helmholtz)
                helmholtzColumn(r[c], columnLength(c), c, kappa2[m], a, b);
            if (forcingScale != 0.0)
                addForcingColumn(r[c], columnLength(c), c, m, forcingScale, layout, amplitude, synthesis, s0, s1, k0, k1, zx, ratio);
        }
        if (m == 0 && flowScale != 0.0)
            for (int c = 0; c < 2; c++)
                for (int k = 0; k < NZ; k++)
                    r[c][k].x += flowScale * flow[c * NZ + k];
        stokesMode(r[0], r[1], r[2], m, kappa2, symbolA, symbolB, horizontal, vertical);
        if (m == 0 && momentsAfter != 0.0)
            meanModeMoments(r, momentsAfter, moments + 4 * (MOMENT_GROUPS + 1));
        for (int c = 0; c < 3; c++)
            for (int k = 0; k < columnLength(c); k++)
                spectrum[spectrumOffset(c) + k * MODES + m] = scaled(normalisation, r[c][k]);
    }
}

// A field's spectra = the thermal forcing's (scale), for the inverse xy transform to make it in real space.
KERNEL void forcingModes(GLOBAL double2* RESTRICT spectrum, double scale, GLOBAL const int* RESTRICT layout, GLOBAL const double* RESTRICT amplitude,
                         GLOBAL const double* RESTRICT synthesis, unsigned int s0, unsigned int s1, unsigned int k0, unsigned int k1,
                         GLOBAL const double* RESTRICT zx, GLOBAL const double* RESTRICT ratio) {
    for (int m = GLOBAL_ID; m < MODES; m += GLOBAL_SIZE)
        for (int c = 0; c < 3; c++) {
            double2 r[NZ];
            for (int k = 0; k < columnLength(c); k++)
                r[k] = make_double2(0.0, 0.0);
            addForcingColumn(r, columnLength(c), c, m, scale, layout, amplitude, synthesis, s0, s1, k0, k1, zx, ratio);
            for (int k = 0; k < columnLength(c); k++)
                spectrum[spectrumOffset(c) + k * MODES + m] = r[k];
        }
}

// p <- (-Lc)^+ rhs mode by mode, the mean pressure removed (the core's PressureProjection::solveNegatedPoisson), unless
// a conjugate-gradient solve it serves has stopped (onlyWhileRunning); the exchange's accumulator is cleared on the way
// (clear), its shares having been taken before.
KERNEL void solvePressureModes(GLOBAL double2* RESTRICT spectrum, GLOBAL const double* RESTRICT factors, GLOBAL const int* RESTRICT solveState,
                               int onlyWhileRunning, GLOBAL mm_ulong* RESTRICT accumulator, int clear) {
    if (clear)
        for (int f = GLOBAL_ID; f < FACES; f += GLOBAL_SIZE)
            accumulator[f] = 0;
    if (onlyWhileRunning && solveState[0] != SELM_CG_RUNNING)
        return;
    for (int m = GLOBAL_ID; m < MODES; m += GLOBAL_SIZE) {
        double2 x[NZ];
        for (int k = 0; k < NZ; k++)
            x[k] = spectrum[k * MODES + m];
        bandedSolve(factors + m * NZ * 2, NZ, 1, x);
        if (m == 0) {
            double2 mean = make_double2(0.0, 0.0);
            for (int k = 0; k < NZ; k++)
                mean = added(mean, x[k]);
            mean = scaled(1.0 / NZ, mean);
            for (int k = 0; k < NZ; k++)
                x[k] = subtracted(x[k], mean);
        }
        for (int k = 0; k < NZ; k++)
            spectrum[k * MODES + m] = x[k];
    }
}
