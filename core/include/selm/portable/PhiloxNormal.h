/*
 * The counter-based standard normals of RandomStream: Philox4x32-10 (Salmon et al., SC'11) and Marsaglia & Tsang's
 * 128-layer ziggurat in Doornik's formulation. Normal n of stream s at step t under the key (k0, k1) is a pure
 * function of those numbers: block n/2 of the counter (n/2, s, t_lo, t_hi) holds normals 2b and 2b+1 (64 bits each),
 * and the rare rejections draw from a side counter of that normal's own (the stream word's top bit set). The
 * ziggurat's tables (layer edges x[0..128], ratios x[i+1]/x[i]) come from RandomStream::zigguratLayers.
 */
#ifndef SELM_PHILOX_NORMAL_H_
#define SELM_PHILOX_NORMAL_H_

#include "selm/portable/Portable.h"

#define SELM_ZIGGURAT_LAYERS 128
#define SELM_ZIGGURAT_R 3.442619855899

/* One Philox4x32-10 block, in place on c[0..3]. */
SELM_PORTABLE void selmPhilox4x32(selm_uint32* c, selm_uint32 k0, selm_uint32 k1) {
    for (int round = 0; round < 10; round++) {
        if (round > 0) {
            k0 += 0x9E3779B9u;
            k1 += 0xBB67AE85u;
        }
        const selm_uint64 p0 = (selm_uint64) 0xD2511F53u * c[0], p1 = (selm_uint64) 0xCD9E8D57u * c[2];
        const selm_uint32 hi0 = (selm_uint32) (p0 >> 32), lo0 = (selm_uint32) p0, hi1 = (selm_uint32) (p1 >> 32), lo1 = (selm_uint32) p1;
        const selm_uint32 c1 = c[1], c3 = c[3];
        c[0] = hi1 ^ c1 ^ k0;
        c[1] = lo1;
        c[2] = hi0 ^ c3 ^ k1;
        c[3] = lo0;
    }
}

/* A uniform in (0, 1] from the high 53 bits, so that log() never sees 0. */
SELM_PORTABLE double selmUniformOpen(selm_uint64 bits) { return (double) ((bits >> 11) + 1) * (1.0 / 9007199254740992.0); }

/* The side counter of one normal's rejections: counter words, key and the block's words not yet used. */
typedef struct {
    selm_uint32 counter[4];
    selm_uint32 k0, k1;
    int used;
    selm_uint32 words[4];
} SelmSideUniforms;

SELM_PORTABLE selm_uint64 selmSideBits(SelmSideUniforms* side) {
    if (side->used >= 3) {
        side->counter[3]++;
        for (int i = 0; i < 4; i++)
            side->words[i] = side->counter[i];
        selmPhilox4x32(side->words, side->k0, side->k1);
        side->used = 0;
    }
    const selm_uint64 bits = ((selm_uint64) side->words[side->used] << 32) | side->words[side->used + 1];
    side->used += 2;
    return bits;
}

/* The full ziggurat, for the 1.2% of samples that miss the first (rectangular) test. */
SELM_PORTABLE double selmZigguratSlow(selm_uint64 bits, SelmSideUniforms* side, SELM_GLOBAL const double* x, SELM_GLOBAL const double* ratio) {
    for (;;) {
        const int layer = (int) (bits & (SELM_ZIGGURAT_LAYERS - 1));
        const double u = 2.0 * selmUniformOpen(bits) - 1.0;  /* the high 53 bits, disjoint from the layer's 7 */
        if (fabs(u) < ratio[layer])
            return u * x[layer];
        if (layer == 0) {
            double tail, y;
            do {
                tail = log(selmUniformOpen(selmSideBits(side))) / SELM_ZIGGURAT_R;
                y = log(selmUniformOpen(selmSideBits(side)));
            } while (-2.0 * y < tail * tail);
            return u < 0 ? tail - SELM_ZIGGURAT_R : SELM_ZIGGURAT_R - tail;
        }
        const double xs = u * x[layer];
        const double f0 = exp(-0.5 * (x[layer] * x[layer] - xs * xs));
        const double f1 = exp(-0.5 * (x[layer + 1] * x[layer + 1] - xs * xs));
        if (f1 + selmUniformOpen(selmSideBits(side)) * (f0 - f1) < 1.0)
            return xs;
        bits = selmSideBits(side);
    }
}

/* The ziggurat past its first test (1.2% of the normals), with the side counter of normal n. */
SELM_PORTABLE_RARE double selmNormalPastFirstTest(selm_uint64 w, selm_uint32 n, selm_uint32 stream, selm_uint32 s0, selm_uint32 s1, selm_uint32 k0,
                                                 selm_uint32 k1, SELM_GLOBAL const double* x, SELM_GLOBAL const double* ratio) {
    SelmSideUniforms side;
    side.counter[0] = n;
    side.counter[1] = stream | 0x80000000u;
    side.counter[2] = s0;
    side.counter[3] = s1 << 8;
    side.k0 = k0;
    side.k1 = k1;
    side.used = 4;
    return selmZigguratSlow(w, &side, x, ratio);
}

/* The normal of the 64 random bits w drawn for normal n (of its stream s and step words s0, s1). */
SELM_PORTABLE double selmNormalFromBits(selm_uint64 w, selm_uint32 n, selm_uint32 stream, selm_uint32 s0, selm_uint32 s1, selm_uint32 k0, selm_uint32 k1,
                                        SELM_GLOBAL const double* x, SELM_GLOBAL const double* ratio) {
    const int layer = (int) (w & (SELM_ZIGGURAT_LAYERS - 1));
    const double u = 2.0 * selmUniformOpen(w) - 1.0;
    if (fabs(u) < ratio[layer])
        return u * x[layer];
    return selmNormalPastFirstTest(w, n, stream, s0, s1, k0, k1, x, ratio);
}

/* Normal n of stream `stream` at step (s0, s1) under the key (k0, k1). */
SELM_PORTABLE double selmNormal(selm_uint32 n, selm_uint32 stream, selm_uint32 s0, selm_uint32 s1, selm_uint32 k0, selm_uint32 k1, SELM_GLOBAL const double* x,
                                SELM_GLOBAL const double* ratio) {
    selm_uint32 c[4];
    c[0] = n / 2;
    c[1] = stream;
    c[2] = s0;
    c[3] = s1;
    selmPhilox4x32(c, k0, k1);
    const selm_uint64 w = (n & 1) ? (((selm_uint64) c[2] << 32) | c[3]) : (((selm_uint64) c[0] << 32) | c[1]);
    return selmNormalFromBits(w, n, stream, s0, s1, k0, k1, x, ratio);
}

#endif
