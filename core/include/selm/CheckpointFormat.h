#ifndef SELM_CHECKPOINT_FORMAT_H_
#define SELM_CHECKPOINT_FORMAT_H_

#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <string>

namespace SELM {

/**
 * The frame of the integrator's block inside an OpenMM checkpoint, apart from what the block holds:
 *   "SELMCKPT"  uint32 format version  uint64 payload length  payload  uint64 FNV-1a checksum of the payload
 * (native byte order, like OpenMM's own checkpoints). Reading refuses another format version, a block that ends
 * early and a payload whose checksum does not match, each with a message that says which.
 */
namespace CheckpointFormat {

/**
 * The format version this build writes; it reads OldestVersion to Version (a payload of an older version lacks later
 * fields: ChannelCheckpoint reads them with their defaults). Version 1 (tag "SELMCKP1") had no version field and no
 * checksum; version 2's payload ends with the fluid, version 3's carries the flow's settings and the particles' own
 * drags after it.
 */
constexpr std::uint32_t Version = 3;
constexpr std::uint32_t OldestVersion = 2;

/** FNV-1a, 64 bits: one pass, no table; any single flipped byte changes it. */
std::uint64_t checksum(const char* data, std::size_t size);

/** Writes payload framed as above. */
void write(std::ostream& out, const std::string& payload);

/** Reads one framed block and returns its payload (its format version into version); throws Error on a bad frame. */
std::string read(std::istream& in, std::uint32_t& version);

} // namespace CheckpointFormat
} // namespace SELM

#endif
