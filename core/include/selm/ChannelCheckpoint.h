#ifndef SELM_CHANNEL_CHECKPOINT_H_
#define SELM_CHANNEL_CHECKPOINT_H_

#include "selm/ChannelFlow.h"
#include "selm/ChannelGrid.h"
#include "selm/GridFields.h"
#include <cstdint>
#include <iosfwd>
#include <vector>

namespace SELM {

/**
 * The binary checkpoint of the channel's state: the grid (Nx, Ny, Nz, h), the random seed, the step count (the
 * random numbers are counter-based, so seed and count are the whole random state), the fluid velocity, and (from
 * format version 3) the flow's settings (the body force, the walls' velocities: they define the state the fluid
 * relaxes to) and the particles' own drags, in the machine's byte order, inside the frame of CheckpointFormat (tag,
 * format version, length, checksum).
 */
struct ChannelCheckpoint {
    std::uint64_t seed = 0, steps = 0;
    FaceField fluid;
    ChannelFlow flow;                   ///< at rest in a version 2 block, which has none
    std::vector<double> particleDrags;  ///< ChannelParameters::particleDrags (empty from a version 2 block: none set)

    static void write(std::ostream& out, const ChannelGrid& grid, std::uint64_t seed, std::uint64_t steps, const FaceField& fluid,
                      const ChannelFlow& flow, const std::vector<double>& particleDrags);
    /**
     * Throws Error for a bad frame (CheckpointFormat), a block of another grid, one whose size does not match its grid,
     * one whose flow is not finite, or a particle drag that is neither 0 (none set) nor a finite number > 0.
     */
    static ChannelCheckpoint read(std::istream& in, const ChannelGrid& grid);
};

} // namespace SELM

#endif
