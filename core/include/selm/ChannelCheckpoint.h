#ifndef SELM_CHANNEL_CHECKPOINT_H_
#define SELM_CHANNEL_CHECKPOINT_H_

#include "selm/ChannelFlow.h"
#include "selm/ChannelGrid.h"
#include "selm/GridFields.h"
#include <cstdint>
#include <iosfwd>

namespace SELM {

/**
 * The binary checkpoint of the channel's state: the grid (Nx, Ny, Nz, h), the random seed, the step count (the
 * random numbers are counter-based, so seed and count are the whole random state), the fluid velocity and the flow's
 * settings (the body force, the walls' velocities: they define the state the fluid relaxes to), in the machine's byte
 * order, inside the frame of CheckpointFormat (tag, format version, length, checksum).
 */
struct ChannelCheckpoint {
    std::uint64_t seed = 0, steps = 0;
    FaceField fluid;
    ChannelFlow flow;  ///< at rest in a version 2 block, which has none

    static void write(std::ostream& out, const ChannelGrid& grid, std::uint64_t seed, std::uint64_t steps, const FaceField& fluid,
                      const ChannelFlow& flow);
    /**
     * Throws Error for a bad frame (CheckpointFormat), a block of another grid, one whose size does not match its grid, or
     * one whose flow is not finite.
     */
    static ChannelCheckpoint read(std::istream& in, const ChannelGrid& grid);
};

} // namespace SELM

#endif
