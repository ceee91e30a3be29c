#include "selm/ChannelCheckpoint.h"
#include "selm/CheckpointFormat.h"
#include "selm/Error.h"
#include <istream>
#include <ostream>
#include <sstream>

namespace SELM {

namespace {
template <class T>
void writeRaw(std::ostream& out, const T& x) {
    out.write(reinterpret_cast<const char*>(&x), sizeof(T));
}
template <class T>
void readRaw(std::istream& in, T& x) {
    in.read(reinterpret_cast<char*>(&x), sizeof(T));
}
} // namespace

void ChannelCheckpoint::write(std::ostream& stream, const ChannelGrid& grid, std::uint64_t seed, std::uint64_t steps, const FaceField& fluid,
                              const ChannelFlow& flow) {
    std::ostringstream out;
    writeRaw(out, grid.nx);
    writeRaw(out, grid.ny);
    writeRaw(out, grid.nz);
    writeRaw(out, grid.h);
    writeRaw(out, seed);
    writeRaw(out, steps);
    for (int c = 0; c < 3; c++)
        out.write(reinterpret_cast<const char*>(fluid[c].data()), sizeof(double) * fluid[c].size());
    for (const auto* a : {&flow.bodyForce, &flow.lowerWall, &flow.upperWall})
        out.write(reinterpret_cast<const char*>(a->data()), sizeof(double) * a->size());
    CheckpointFormat::write(stream, out.str());
}

ChannelCheckpoint ChannelCheckpoint::read(std::istream& stream, const ChannelGrid& grid) {
    std::uint32_t version;
    std::istringstream in(CheckpointFormat::read(stream, version));
    ChannelGrid g;
    readRaw(in, g.nx);
    readRaw(in, g.ny);
    readRaw(in, g.nz);
    readRaw(in, g.h);
    if (!in)
        throw Error("the checkpoint's integrator block is too short for its grid");
    if (g != grid)
        throw Error("the checkpoint was written for a different grid");
    ChannelCheckpoint checkpoint;
    readRaw(in, checkpoint.seed);
    readRaw(in, checkpoint.steps);
    checkpoint.fluid = FaceField(grid);
    for (int c = 0; c < 3; c++)
        in.read(reinterpret_cast<char*>(checkpoint.fluid[c].data()), sizeof(double) * checkpoint.fluid[c].size());
    if (version >= 3)
        for (auto* a : {&checkpoint.flow.bodyForce, &checkpoint.flow.lowerWall, &checkpoint.flow.upperWall})
            in.read(reinterpret_cast<char*>(a->data()), sizeof(double) * a->size());
    if (!in || in.peek() != std::char_traits<char>::eof())
        throw Error("the checkpoint's integrator block does not match its grid's size");
    try {
        checkpoint.flow.validate();
    } catch (const Error& e) {
        throw Error(std::string("the checkpoint's flow: ") + e.what());
    }
    return checkpoint;
}

} // namespace SELM
