#ifndef SELM_CHANNEL_CHECKPOINT_H_
#define SELM_CHANNEL_CHECKPOINT_H_

#include "selm/ChannelGrid.h"
#include "selm/GridFields.h"
#include <cstdint>
#include <iosfwd>

namespace SELM {

/**
 * The binary checkpoint of the channel's state: the grid (Nx, Ny, Nz, h), the random seed, the step count (the
 * random numbers are counter-based, so seed and count are the whole random state) and the fluid velocity, in the
 * machine's byte order, inside the frame of CheckpointFormat (tag, format version, length, checksum).
 */
struct ChannelCheckpoint {
    std::uint64_t seed = 0, steps = 0;
    FaceField fluid;

    static void write(std::ostream& out, const ChannelGrid& grid, std::uint64_t seed, std::uint64_t steps, const FaceField& fluid);
    /** Throws Error for a bad frame (CheckpointFormat), a block of another grid, or one whose size does not match its grid. */
    static ChannelCheckpoint read(std::istream& in, const ChannelGrid& grid);
};

} // namespace SELM

#endif
