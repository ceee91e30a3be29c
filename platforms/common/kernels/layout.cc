// The layout of fields on the device. A face field holds the three components one after the other as stacks of z
// planes, component c's level k at fieldOffset(c) + (k NX + i) NY + j (NZ levels for u and v, NZ-1 for w), so that one
// batched xy transform takes every plane of a field; a cell field is at (k NX + i) NY + j. Their xy spectra keep the
// planes in the same order: level k of component c's mode m (kx NYH + ky) at spectrumOffset(c) + k MODES + m.

#define PLANE (NX * NY)
#define U_OFFSET 0
#define V_OFFSET (NZ * PLANE)
#define W_OFFSET (2 * NZ * PLANE)

DEVICE int fieldOffset(int c) { return c == 0 ? U_OFFSET : c == 1 ? V_OFFSET : W_OFFSET; }
DEVICE int columnLength(int c) { return c == 2 ? NZ - 1 : NZ; }

#define MODES (NX * NYH)

DEVICE int spectrumOffset(int c) { return (c == 0 ? 0 : c == 1 ? NZ : 2 * NZ) * MODES; }

// (D f)_cell of a field given by its values at the cell's six faces (StaggeredOperators::divergence's sums).
DEVICE double divergenceOf(double uLow, double uHigh, double vLow, double vHigh, double wLow, double wHigh) {
    return NZ == 1 ? INV_H * ((uHigh - uLow) + vHigh - vLow) : INV_H * ((uHigh - uLow) + vHigh - vLow + wHigh - wLow);
}
