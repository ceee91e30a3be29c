#include "selm/ChannelCheckpoint.h"
#include "selm/CheckpointFormat.h"
#include "selm/Error.h"
#include <cmath>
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
                              const ChannelFlow& flow, const std::vector<double>& particleDrags) {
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
    writeRaw(out, (std::uint64_t) particleDrags.size());
    out.write(reinterpret_cast<const char*>(particleDrags.data()), sizeof(double) * particleDrags.size());
    CheckpointFormat::write(stream, out.str());
}

ChannelCheckpoint ChannelCheckpoint::read(std::istream& stream, const ChannelGrid& grid) {
    std::uint32_t version;
    const std::string payload = CheckpointFormat::read(stream, version);
    std::istringstream in(payload);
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
    if (version >= 3) {
        for (auto* a : {&checkpoint.flow.bodyForce, &checkpoint.flow.lowerWall, &checkpoint.flow.upperWall})
            in.read(reinterpret_cast<char*>(a->data()), sizeof(double) * a->size());
        std::uint64_t count = 0;
        readRaw(in, count);
        // The count is checked against what the block holds before anything is allocated for it.
        if (!in || count > (payload.size() - (std::size_t) in.tellg()) / sizeof(double))
            throw Error("the checkpoint's integrator block does not match its grid's size");
        checkpoint.particleDrags.resize((std::size_t) count);
        in.read(reinterpret_cast<char*>(checkpoint.particleDrags.data()), sizeof(double) * checkpoint.particleDrags.size());
        for (std::size_t i = 0; in && i < checkpoint.particleDrags.size(); i++) {
            const double drag = checkpoint.particleDrags[i];
            if (drag != 0.0 && !(drag > 0.0 && std::isfinite(drag))) {
                std::ostringstream m;
                m << "the checkpoint's drag of particle " << i << " is " << drag << " Da/ps; it must be a finite number > 0 (or 0: none set)";
                throw Error(m.str());
            }
        }
    }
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
