#include "selm/RandomStream.h"
#include "selm/Vectorised.h"
#include "selm/portable/PhiloxNormal.h"
#include <algorithm>
#include <array>
#include <cmath>

namespace SELM {

namespace {

/**
 * Marsaglia & Tsang's (2000) ziggurat for the standard normal, 128 layers, in Doornik's (2005) formulation: x[i]
 * are the layer edges with x[0] = v/f(r) for the base layer and x[128] = 0, ratio[i] = x[i+1]/x[i].
 * 98.8% of the samples take the first test and cost one multiplication.
 */
struct Ziggurat {
    static constexpr int Layers = SELM_ZIGGURAT_LAYERS;
    static constexpr double R = SELM_ZIGGURAT_R;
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
    for (int i = 0; i < 4; i++)
        out[i] = counter[i];
    selmPhilox4x32(out, key[0], key[1]);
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
        for (std::size_t normal = firstNormal; normal < lastNormal; normal++)
            out[done++] = selmNormalFromBits(bits[normal - 2 * firstBlock], (std::uint32_t) normal, stream, s0, s1, k0, k1, z.x.data(), z.ratio.data());
    }
}

} // namespace SELM
