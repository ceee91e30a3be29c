#include "selm/ChannelCheckpoint.h"
#include "selm/Error.h"
#include <cstring>
#include <istream>
#include <ostream>

namespace SELM {

namespace {
const char CheckpointTag[8] = {'S', 'E', 'L', 'M', 'C', 'K', 'P', '1'};
template <class T>
void writeRaw(std::ostream& out, const T& x) {
    out.write(reinterpret_cast<const char*>(&x), sizeof(T));
}
template <class T>
void readRaw(std::istream& in, T& x) {
    in.read(reinterpret_cast<char*>(&x), sizeof(T));
}
} // namespace

void ChannelCheckpoint::write(std::ostream& out, const ChannelGrid& grid, std::uint64_t seed, std::uint64_t steps, const FaceField& fluid) {
    out.write(CheckpointTag, sizeof(CheckpointTag));
    writeRaw(out, grid.nx);
    writeRaw(out, grid.ny);
    writeRaw(out, grid.nz);
    writeRaw(out, grid.h);
    writeRaw(out, seed);
    writeRaw(out, steps);
    for (int c = 0; c < 3; c++)
        out.write(reinterpret_cast<const char*>(fluid[c].data()), sizeof(double) * fluid[c].size());
}

ChannelCheckpoint ChannelCheckpoint::read(std::istream& in, const ChannelGrid& grid) {
    char tag[sizeof(CheckpointTag)];
    in.read(tag, sizeof(tag));
    if (!in || std::memcmp(tag, CheckpointTag, sizeof(tag)) != 0)
        throw Error("the checkpoint does not hold SELM channel data");
    ChannelGrid g;
    readRaw(in, g.nx);
    readRaw(in, g.ny);
    readRaw(in, g.nz);
    readRaw(in, g.h);
    if (g != grid)
        throw Error("the checkpoint was written for a different grid");
    ChannelCheckpoint checkpoint;
    readRaw(in, checkpoint.seed);
    readRaw(in, checkpoint.steps);
    checkpoint.fluid = FaceField(grid);
    for (int c = 0; c < 3; c++)
        in.read(reinterpret_cast<char*>(checkpoint.fluid[c].data()), sizeof(double) * checkpoint.fluid[c].size());
    if (!in)
        throw Error("the checkpoint is truncated");
    return checkpoint;
}

} // namespace SELM
