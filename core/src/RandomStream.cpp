#include "selm/RandomStream.h"
#include "selm/Vectorised.h"
#include <algorithm>
#include <array>
#include <cmath>

namespace SELM {

namespace {

struct Block {
    std::uint32_t x[4];
};

inline void mulhilo(std::uint32_t a, std::uint32_t b, std::uint32_t& hi, std::uint32_t& lo) {
    const std::uint64_t p = (std::uint64_t) a * b;
    hi = (std::uint32_t) (p >> 32);
    lo = (std::uint32_t) p;
}

inline Block philox4x32_10(Block ctr, std::uint32_t k0, std::uint32_t k1) {
    for (int round = 0; round < 10; round++) {
        if (round > 0) {
            k0 += 0x9E3779B9u;
            k1 += 0xBB67AE85u;
        }
        std::uint32_t hi0, lo0, hi1, lo1;
        mulhilo(0xD2511F53u, ctr.x[0], hi0, lo0);
        mulhilo(0xCD9E8D57u, ctr.x[2], hi1, lo1);
        ctr = Block{{hi1 ^ ctr.x[1] ^ k0, lo1, hi0 ^ ctr.x[3] ^ k1, lo0}};
    }
    return ctr;
}

// A uniform in (0, 1] from 53 random bits, so that log() never sees 0.
inline double uniformOpen(std::uint64_t bits) { return ((bits >> 11) + 1) * (1.0 / 9007199254740992.0); }

/**
 * Marsaglia & Tsang's (2000) ziggurat for the standard normal, 128 layers, in Doornik's (2005) formulation: x[i]
 * are the layer edges with x[0] = v/f(r) for the base layer and x[128] = 0, ratio[i] = x[i+1]/x[i].
 * 98.8% of the samples take the first test and cost one multiplication.
 */
struct Ziggurat {
    static constexpr int Layers = 128;
    static constexpr double R = 3.442619855899;
    static constexpr double V = 9.91256303526217e-3;
    std::array<double, Layers + 1> x;
    std::array<double, Layers> ratio;
    Ziggurat() {
        double f = std::exp(-0.5 * R * R);
        x[0] = V / f;
        x[1] = R;
        x[Layers] = 0.0;
        for (int i = 2; i < Layers; i++) {
            x[i] = std::sqrt(-2.0 * std::log(V / x[i - 1] + f));
            f = std::exp(-0.5 * x[i] * x[i]);
        }
        for (int i = 0; i < Layers; i++)
            ratio[i] = x[i + 1] / x[i];
    }
};

const Ziggurat zigguratTables;

// Extra uniforms for the rare rejections come from a side counter of their own, so normal i still depends on
// (seed, step, stream, i) only.
struct SideUniforms {
    std::uint32_t k0, k1;
    Block ctr;
    int used = 4;
    std::uint32_t words[4];
    std::uint64_t nextBits() {
        if (used >= 3) {
            ctr.x[3]++;
            const Block b = philox4x32_10(ctr, k0, k1);
            for (int i = 0; i < 4; i++)
                words[i] = b.x[i];
            used = 0;
        }
        const std::uint64_t bits = ((std::uint64_t) words[used] << 32) | words[used + 1];
        used += 2;
        return bits;
    }
    double next() { return uniformOpen(nextBits()); }
};

// The full ziggurat, for the samples that miss the first (rectangular) test.
double slowNormal(std::uint64_t bits, SideUniforms& side) {
    const Ziggurat& z = zigguratTables;
    for (;;) {
        const int layer = (int) (bits & (Ziggurat::Layers - 1));
        const double u = 2.0 * uniformOpen(bits) - 1.0;  // uses the high 53 bits, disjoint from the layer's 7
        if (std::abs(u) < z.ratio[layer])
            return u * z.x[layer];
        if (layer == 0) {
            double tail, y;
            do {
                tail = std::log(side.next()) / Ziggurat::R;
                y = std::log(side.next());
            } while (-2.0 * y < tail * tail);
            return u < 0 ? tail - Ziggurat::R : Ziggurat::R - tail;
        }
        const double x = u * z.x[layer];
        const double f0 = std::exp(-0.5 * (z.x[layer] * z.x[layer] - x * x));
        const double f1 = std::exp(-0.5 * (z.x[layer + 1] * z.x[layer + 1] - x * x));
        if (f1 + side.next() * (f0 - f1) < 1.0)
            return x;
        bits = side.nextBits();
    }
}

// Philox over many consecutive blocks at once, in structure-of-arrays form so that the compiler runs the rounds
// of several blocks side by side in vector registers (built for AVX-512 and AVX2 as well as the baseline, picked at
// load time; integer arithmetic, so the numbers are the same either way).
constexpr std::size_t PhiloxLanes = 256;
SELM_VECTORISED_INTEGER void philoxBlocks(std::uint32_t firstBlock, std::size_t numBlocks, std::uint32_t stream,
                                                                                  std::uint32_t s0, std::uint32_t s1, std::uint32_t key0,
                                                                                  std::uint32_t key1, std::uint64_t* words) {
    std::uint32_t c0[PhiloxLanes], c1[PhiloxLanes], c2[PhiloxLanes], c3[PhiloxLanes];
    for (std::size_t b = 0; b < numBlocks; b++) {
        c0[b] = firstBlock + (std::uint32_t) b;
        c1[b] = stream;
        c2[b] = s0;
        c3[b] = s1;
    }
    std::uint32_t k0 = key0, k1 = key1;
    for (int round = 0; round < 10; round++) {
        if (round > 0) {
            k0 += 0x9E3779B9u;
            k1 += 0xBB67AE85u;
        }
        for (std::size_t b = 0; b < numBlocks; b++) {
            const std::uint64_t p0 = (std::uint64_t) 0xD2511F53u * c0[b], p1 = (std::uint64_t) 0xCD9E8D57u * c2[b];
            const std::uint32_t hi0 = (std::uint32_t) (p0 >> 32), lo0 = (std::uint32_t) p0, hi1 = (std::uint32_t) (p1 >> 32), lo1 = (std::uint32_t) p1;
            c0[b] = hi1 ^ c1[b] ^ k0;
            c1[b] = lo1;
            c2[b] = hi0 ^ c3[b] ^ k1;
            c3[b] = lo0;
        }
    }
    for (std::size_t b = 0; b < numBlocks; b++) {
        words[2 * b] = ((std::uint64_t) c0[b] << 32) | c1[b];
        words[2 * b + 1] = ((std::uint64_t) c2[b] << 32) | c3[b];
    }
}

} // namespace

void RandomStream::zigguratLayers(double* edges, double* ratios) {
    std::copy(zigguratTables.x.begin(), zigguratTables.x.end(), edges);
    std::copy(zigguratTables.ratio.begin(), zigguratTables.ratio.end(), ratios);
}

void RandomStream::philoxBlock(const std::uint32_t counter[4], const std::uint32_t key[2], std::uint32_t out[4]) {
    const Block r = philox4x32_10(Block{{counter[0], counter[1], counter[2], counter[3]}}, key[0], key[1]);
    for (int i = 0; i < 4; i++)
        out[i] = r.x[i];
}

void RandomStream::fillNormals(std::uint64_t step, std::uint32_t stream, std::size_t first, std::size_t count, double* out) const {
    const std::uint32_t k0 = (std::uint32_t) seed_, k1 = (std::uint32_t) (seed_ >> 32);
    // Block b of (stream, step) holds normals 2b and 2b+1 (64 bits each); 2^32 blocks per stream and step are
    // far more than any grid needs. The side counter of a normal sets the top bit of the stream word.
    const std::uint32_t s0 = (std::uint32_t) step, s1 = (std::uint32_t) (step >> 32);
    const Ziggurat& z = zigguratTables;
    constexpr std::size_t Chunk = PhiloxLanes - 1;
    std::uint64_t bits[2 * PhiloxLanes];
    for (std::size_t done = 0; done < count;) {
        // Whole blocks covering normals [first + done, first + done + chunk): a tight, branch-free loop.
        const std::size_t firstNormal = first + done, firstBlock = firstNormal / 2;
        const std::size_t lastNormal = std::min(first + count, firstNormal + 2 * Chunk - 1);
        const std::size_t numBlocks = (lastNormal - 1) / 2 - firstBlock + 1;
        philoxBlocks((std::uint32_t) firstBlock, numBlocks, stream, s0, s1, k0, k1, bits);
        for (std::size_t normal = firstNormal; normal < lastNormal; normal++) {
            const std::uint64_t w = bits[normal - 2 * firstBlock];
            const int layer = (int) (w & (Ziggurat::Layers - 1));
            const double u = 2.0 * uniformOpen(w) - 1.0;  // the high 53 bits, disjoint from the layer's 7
            if (std::abs(u) < z.ratio[layer]) {
                out[done++] = u * z.x[layer];
            } else {
                SideUniforms side{k0, k1, Block{{(std::uint32_t) normal, stream | 0x80000000u, s0, s1 << 8}}, 4, {0, 0, 0, 0}};
                out[done++] = slowNormal(w, side);
            }
        }
    }
}

} // namespace SELM
