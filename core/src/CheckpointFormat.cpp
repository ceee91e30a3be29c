#include "selm/CheckpointFormat.h"
#include "selm/Error.h"
#include <algorithm>
#include <cstring>
#include <istream>
#include <ostream>

namespace SELM {
namespace CheckpointFormat {

namespace {
const char Tag[8] = {'S', 'E', 'L', 'M', 'C', 'K', 'P', 'T'};
const char TagOfVersion1[8] = {'S', 'E', 'L', 'M', 'C', 'K', 'P', '1'};

[[noreturn]] void refuse(const std::string& why) { throw Error(why); }

template <class T>
void writeRaw(std::ostream& out, const T& x) {
    out.write(reinterpret_cast<const char*>(&x), sizeof(T));
}
template <class T>
bool readRaw(std::istream& in, T& x) {
    return bool(in.read(reinterpret_cast<char*>(&x), sizeof(T)));
}
} // namespace

std::uint64_t checksum(const char* data, std::size_t size) {
    std::uint64_t hash = 0xcbf29ce484222325ULL;
    for (std::size_t i = 0; i < size; i++) {
        hash ^= (unsigned char) data[i];
        hash *= 0x100000001b3ULL;
    }
    return hash;
}

void write(std::ostream& out, const std::string& payload) {
    out.write(Tag, sizeof(Tag));
    writeRaw(out, Version);
    writeRaw(out, (std::uint64_t) payload.size());
    out.write(payload.data(), payload.size());
    writeRaw(out, checksum(payload.data(), payload.size()));
}

std::string read(std::istream& in, std::uint32_t& version) {
    const std::string readable = (OldestVersion == Version ? "version " + std::to_string(Version)
                                                           : "versions " + std::to_string(OldestVersion) + " to " + std::to_string(Version));
    char tag[sizeof(Tag)];
    if (!in.read(tag, sizeof(tag)))
        refuse("the checkpoint is truncated (it ends before the integrator's block)");
    if (std::memcmp(tag, TagOfVersion1, sizeof(tag)) == 0)
        refuse("the checkpoint's integrator block has format version 1; this build reads " + readable);
    if (std::memcmp(tag, Tag, sizeof(tag)) != 0)
        refuse("the checkpoint does not hold SELM channel data (or is corrupted: its integrator block does not start with the tag)");
    std::uint64_t size;
    if (!readRaw(in, version))
        refuse("the checkpoint is truncated (in the integrator block's header)");
    if (version < OldestVersion || version > Version)
        refuse("the checkpoint's integrator block has format version " + std::to_string(version) + "; this build reads " + readable +
               " (or the checkpoint is corrupted)");
    if (!readRaw(in, size))
        refuse("the checkpoint is truncated (in the integrator block's header)");
    // Read in pieces: a corrupted length must not make us allocate more than the stream holds.
    std::string payload;
    const std::size_t Piece = 1 << 20;
    while (payload.size() < size) {
        const std::size_t n = (std::size_t) std::min<std::uint64_t>(Piece, size - payload.size());
        const std::size_t start = payload.size();
        payload.resize(start + n);
        if (!in.read(&payload[start], n))
            refuse("the checkpoint is truncated (the integrator block holds fewer bytes than its header says, " + std::to_string(size) + ")");
    }
    std::uint64_t stored;
    if (!readRaw(in, stored))
        refuse("the checkpoint is truncated (it ends before the integrator block's checksum)");
    if (stored != checksum(payload.data(), payload.size()))
        refuse("the checkpoint is corrupted (checksum mismatch in the integrator block)");
    return payload;
}

} // namespace CheckpointFormat
} // namespace SELM
