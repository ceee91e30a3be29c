#ifndef SELM_RANDOM_STREAM_H_
#define SELM_RANDOM_STREAM_H_

#include <cstddef>
#include <cstdint>

namespace SELM {

/**
 * Counter-based Gaussian random numbers (Philox4x32-10, Salmon et al., SC'11). Normal number i of
 * stream s at step n is a pure function of (seed, n, s, i): a trajectory depends only on the seed, a
 * checkpoint only needs the step counter, and any number of threads can fill disjoint ranges and get
 * the same numbers. Two normals per Philox block (64 bits each), by the ziggurat method; its rare rejections
 * draw from a side counter of that normal's own.
 */
class RandomStream {
public:
    explicit RandomStream(std::uint64_t seed = 0) : seed_(seed) {}
    std::uint64_t seed() const { return seed_; }
    void setSeed(std::uint64_t seed) { seed_ = seed; }

    /** out[0 .. count) = normals first .. first+count of stream `stream` at step `step`. */
    void fillNormals(std::uint64_t step, std::uint32_t stream, std::size_t first, std::size_t count, double* out) const;
    void fillNormals(std::uint64_t step, std::uint32_t stream, std::size_t count, double* out) const {
        fillNormals(step, stream, 0, count, out);
    }

    /**
     * The ziggurat's layer edges x[0..128] and ratios x[i+1]/x[i] (129 and 128 numbers), for generators run
     * elsewhere (a device) that must draw the same normals.
     */
    static void zigguratLayers(double* edges, double* ratios);

    /** One Philox4x32-10 block (exposed for the known-answer test). */
    static void philoxBlock(const std::uint32_t counter[4], const std::uint32_t key[2], std::uint32_t out[4]);

private:
    std::uint64_t seed_;
};

} // namespace SELM

#endif
