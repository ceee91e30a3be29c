#ifndef SELM_CHANNEL_CHECKPOINT_H_
#define SELM_CHANNEL_CHECKPOINT_H_

#include "selm/ChannelGrid.h"
#include "selm/GridFields.h"
#include <cstdint>
#include <iosfwd>

namespace SELM {

/**
 * The binary checkpoint of the channel's state: a tag, the grid (Nx, Ny, Nz, h), the random seed, the step count
 * (the random numbers are counter-based, so seed and count are the whole random state) and the fluid velocity,
 * in the machine's byte order.
 */
struct ChannelCheckpoint {
    std::uint64_t seed = 0, steps = 0;
    FaceField fluid;

    static void write(std::ostream& out, const ChannelGrid& grid, std::uint64_t seed, std::uint64_t steps, const FaceField& fluid);
    /** Throws Error when the stream holds no checkpoint, one of another grid, or a truncated one. */
    static ChannelCheckpoint read(std::istream& in, const ChannelGrid& grid);
};

} // namespace SELM

#endif
