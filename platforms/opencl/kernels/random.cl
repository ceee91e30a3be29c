// Counter-based normals, the core's RandomStream (Philox4x32-10 and the 128-layer ziggurat) on the device:
// normal n of stream s at step (s0, s1) under the key (k0, k1) is the same number as on the host (the rare
// rejections use exp and log, which may round differently in the last bit).

uint4 philox4x32_10(uint4 c, uint k0, uint k1) {
    for (int round = 0; round < 10; round++) {
        if (round > 0) {
            k0 += 0x9E3779B9u;
            k1 += 0xBB67AE85u;
        }
        const uint hi0 = mul_hi(0xD2511F53u, c.x), lo0 = 0xD2511F53u * c.x;
        const uint hi1 = mul_hi(0xCD9E8D57u, c.z), lo1 = 0xCD9E8D57u * c.z;
        c = (uint4) (hi1 ^ c.y ^ k0, lo1, hi0 ^ c.w ^ k1, lo0);
    }
    return c;
}

// A uniform in (0, 1] from the high 53 bits.
double uniformOpen(ulong bits) { return (double) ((bits >> 11) + 1) * (1.0 / 9007199254740992.0); }

// The side counter of one normal's rejections.
typedef struct {
    uint4 ctr;
    uint k0, k1;
    int used;
    uint words[4];
} SideUniforms;

ulong sideBits(SideUniforms* side) {
    if (side->used >= 3) {
        side->ctr.w++;
        const uint4 b = philox4x32_10(side->ctr, side->k0, side->k1);
        side->words[0] = b.x;
        side->words[1] = b.y;
        side->words[2] = b.z;
        side->words[3] = b.w;
        side->used = 0;
    }
    const ulong bits = ((ulong) side->words[side->used] << 32) | side->words[side->used + 1];
    side->used += 2;
    return bits;
}

double zigguratSlow(ulong bits, SideUniforms* side, __global const double* restrict zx, __global const double* restrict ratio) {
    const double R = 3.442619855899;
    for (;;) {
        const int layer = (int) (bits & 127);
        const double u = 2.0 * uniformOpen(bits) - 1.0;
        if (fabs(u) < ratio[layer])
            return u * zx[layer];
        if (layer == 0) {
            double tail, y;
            do {
                tail = log(uniformOpen(sideBits(side))) / R;
                y = log(uniformOpen(sideBits(side)));
            } while (-2.0 * y < tail * tail);
            return u < 0 ? tail - R : R - tail;
        }
        const double x = u * zx[layer];
        const double f0 = exp(-0.5 * (zx[layer] * zx[layer] - x * x));
        const double f1 = exp(-0.5 * (zx[layer + 1] * zx[layer + 1] - x * x));
        if (f1 + uniformOpen(sideBits(side)) * (f0 - f1) < 1.0)
            return x;
        bits = sideBits(side);
    }
}

double normalAt(uint n, uint stream, uint s0, uint s1, uint k0, uint k1, __global const double* restrict zx, __global const double* restrict ratio) {
    const uint4 b = philox4x32_10((uint4) (n / 2, stream, s0, s1), k0, k1);
    const ulong w = (n & 1) ? (((ulong) b.z << 32) | b.w) : (((ulong) b.x << 32) | b.y);
    const int layer = (int) (w & 127);
    const double u = 2.0 * uniformOpen(w) - 1.0;
    if (fabs(u) < ratio[layer])
        return u * zx[layer];
    SideUniforms side;
    side.ctr = (uint4) (n, stream | 0x80000000u, s0, s1 << 8);
    side.k0 = k0;
    side.k1 = k1;
    side.used = 4;
    return zigguratSlow(w, &side, zx, ratio);
}

__kernel void fillNormals(__global double* restrict out, int count, uint stream, uint s0, uint s1, uint k0, uint k1,
                          __global const double* restrict zx, __global const double* restrict ratio) {
    for (int n = get_global_id(0); n < count; n += get_global_size(0))
        out[n] = normalAt((uint) n, stream, s0, s1, k0, k1, zx, ratio);
}
