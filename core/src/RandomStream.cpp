#include "selm/RandomStream.h"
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

Block philox4x32_10(Block ctr, std::uint32_t k0, std::uint32_t k1) {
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

// A uniform in (0, 1] from 64 random bits (53 significant), so that log() never sees 0.
inline double uniformOpen(std::uint32_t hi, std::uint32_t lo) {
    const std::uint64_t bits = ((std::uint64_t) hi << 32 | lo) >> 11;
    return (bits + 1) * (1.0 / 9007199254740992.0);
}

} // namespace

void RandomStream::philoxBlock(const std::uint32_t counter[4], const std::uint32_t key[2], std::uint32_t out[4]) {
    const Block r = philox4x32_10(Block{{counter[0], counter[1], counter[2], counter[3]}}, key[0], key[1]);
    for (int i = 0; i < 4; i++)
        out[i] = r.x[i];
}

void RandomStream::fillNormals(std::uint64_t step, std::uint32_t stream, std::size_t first, std::size_t count, double* out) const {
    const std::uint32_t k0 = (std::uint32_t) seed_, k1 = (std::uint32_t) (seed_ >> 32);
    std::size_t i = 0;
    for (std::size_t blockIndex = first / 2; i < count; blockIndex++) {
        // 2^32 blocks (8.6e9 normals) per stream and step are far more than any grid needs.
        const Block ctr{{(std::uint32_t) blockIndex, stream, (std::uint32_t) step, (std::uint32_t) (step >> 32)}};
        const Block r = philox4x32_10(ctr, k0, k1);
        const double radius = std::sqrt(-2.0 * std::log(uniformOpen(r.x[0], r.x[1])));
        const double angle = 2.0 * M_PI * uniformOpen(r.x[2], r.x[3]);
        out[i++] = radius * std::cos(angle);
        if (i < count)
            out[i++] = radius * std::sin(angle);
    }
}

} // namespace SELM
