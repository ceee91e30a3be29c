// The spectral thermal forcing straight into mode space (the core's SpectralThermalForcing::addModes): the
// Hermitian coefficients of each (mode, level) from the normals, then the sine synthesis along z as a product
// with FFTW's RODFT01 (u, v) or RODFT00 (w) matrix. Mode m's coefficients come from the normals at
// layout[m] = (source mode, first normal, kind): kind 0 one real normal per level, 1 a pair per level, 2 the
// conjugate of the source mode's pair (the half spectrum's self-conjugate planes).

double2 forcingCoefficient(__global const double* restrict normals, __global const double* restrict amplitude, int4 layout, int len, int n, double scale) {
    const double a = scale * amplitude[layout.x * len + n];
    if (layout.z == 0)
        return (double2) (a * normals[layout.y + n], 0.0);
    const double halfVariance = sqrt(0.5);
    const double re = halfVariance * normals[layout.y + 2 * n], im = halfVariance * normals[layout.y + 2 * n + 1];
    return (double2) (a * re, layout.z == 1 ? a * im : -a * im);
}

// spectrum += the forcing of one component (len levels), scale = the step's amplitude times Nx Ny.
__kernel void addSpectralForcing(__global double2* restrict spectrum, int len, __global const double* restrict normals,
                                 __global const double* restrict amplitude, __global const int4* restrict layout,
                                 int layoutOffset, __global const double* restrict synthesis, double scale) {
    for (int item = get_global_id(0); item < MODES * len; item += get_global_size(0)) {
        const int l = item / MODES, m = item % MODES;
        const int4 where = layout[layoutOffset + m];
        double2 sum = (double2) (0.0, 0.0);
        for (int n = 0; n < len; n++)
            sum += synthesis[l * len + n] * forcingCoefficient(normals, amplitude, where, len, n, scale);
        spectrum[item] += sum;
    }
}
