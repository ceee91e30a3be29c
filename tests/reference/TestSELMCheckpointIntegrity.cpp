// The integrator's checkpoint block is refused when it is corrupted, of another format version or truncated.
#include "SELMTestSystems.h"
#include <cstdint>
#include <cstring>
#include <gtest/gtest.h>
#include <sstream>

using namespace SELM;
using namespace SELM::Test;
using OpenMM::Vec3;

namespace {

const Channel channel{8, 8, 4, 1.0};
const std::vector<Vec3> centres = {Vec3(2.1, 3.2, 2.5), Vec3(6.0, 6.1, 1.2)};
const int Seed = 4711, Steps = 5;

struct Simulation {
    std::unique_ptr<OpenMM::System> system;
    std::unique_ptr<SELMChannelIntegrator> integrator;
    std::unique_ptr<OpenMM::Context> context;
    Simulation(const std::string& platform, int seed) {
        system = trappedParticles(channel, centres, 2000.0, 300.0);
        integrator = waterIntegrator(channel, 0.5, 2e4);
        integrator->setRandomNumberSeed(seed);
        context = std::make_unique<OpenMM::Context>(*system, *integrator, OpenMM::Platform::getPlatformByName(platform));
        context->setPositions(centres);
    }
};

template <class T>
std::string bytes(const T& x) {
    return std::string(reinterpret_cast<const char*>(&x), sizeof(T));
}

// Where the plugin's grid record (nx, ny, nz, h) is followed by the seed and the step count: found by content, so
// that the test does not depend on the frame around the block.
std::size_t gridRecord(const std::string& checkpoint) {
    const std::string record = bytes(channel.nx) + bytes(channel.ny) + bytes(channel.nz) + bytes(channel.h) + bytes((std::uint64_t) Seed) +
                               bytes((std::uint64_t) Steps);
    const std::size_t at = checkpoint.find(record);
    EXPECT_NE(at, std::string::npos) << "the grid, seed and step count were not found in the checkpoint";
    EXPECT_EQ(checkpoint.find(record, at + 1), std::string::npos);
    return at;
}
const std::size_t SeedOffset = 3 * sizeof(int) + sizeof(double), StepsOffset = SeedOffset + sizeof(std::uint64_t);

class CheckpointIntegrity : public ::testing::TestWithParam<std::string> {
protected:
    void SetUp() override {
        loadPlugins();
        Simulation s(GetParam(), Seed);
        s.integrator->step(Steps);
        std::stringstream out;
        s.context->createCheckpoint(out);
        checkpoint = out.str();
    }
    // Loads a checkpoint into a fresh Context; returns the exception's message ("" when it loaded).
    std::string load(const std::string& data) {
        Simulation target(GetParam(), 1);
        std::stringstream in(data);
        try {
            target.context->loadCheckpoint(in);
        } catch (const OpenMM::OpenMMException& e) {
            return e.what();
        }
        return "";
    }
    std::string flipped(std::size_t at) const {
        std::string c = checkpoint;
        c.at(at) ^= 0x10;
        return c;
    }
    std::string checkpoint;
};

} // namespace

TEST_P(CheckpointIntegrity, TheUnchangedCheckpointLoads) { EXPECT_EQ(load(checkpoint), ""); }

TEST_P(CheckpointIntegrity, AFlippedByteInTheSeedIsRefusedAsCorrupted) {
    const std::size_t at = gridRecord(checkpoint) + SeedOffset;
    EXPECT_NE(load(flipped(at)).find("the checkpoint is corrupted (checksum mismatch"), std::string::npos) << load(flipped(at));
    EXPECT_NE(load(flipped(at + 3)).find("checksum mismatch"), std::string::npos);
}

TEST_P(CheckpointIntegrity, AFlippedByteInTheStepCountIsRefusedAsCorrupted) {
    const std::size_t at = gridRecord(checkpoint) + StepsOffset;
    EXPECT_NE(load(flipped(at)).find("the checkpoint is corrupted (checksum mismatch"), std::string::npos) << load(flipped(at));
}

TEST_P(CheckpointIntegrity, AFlippedByteInTheFluidIsRefusedAsCorrupted) {
    const std::size_t fluid = gridRecord(checkpoint) + StepsOffset + sizeof(std::uint64_t);
    for (std::size_t at : {fluid, fluid + 1001, fluid + 8 * channel.nx * channel.ny * channel.nz * 3 - 8 * 64 - 1})
        EXPECT_NE(load(flipped(at)).find("checksum mismatch"), std::string::npos) << "byte " << at;
}

TEST_P(CheckpointIntegrity, AnotherFormatVersionIsRefusedNamingBothVersions) {
    const std::size_t tag = checkpoint.find("SELMCKPT");
    ASSERT_NE(tag, std::string::npos) << "the integrator block carries no format tag";
    std::string c = checkpoint;
    const std::uint32_t version = 7;
    std::memcpy(&c[tag + 8], &version, sizeof(version));
    const std::string message = load(c);
    EXPECT_NE(message.find("format version 7; this build reads versions 2 to 3"), std::string::npos) << message;
    // A block of the first format (no version field, no checksum) is named as version 1.
    std::string old = checkpoint;
    old.replace(tag, 8, "SELMCKP1");
    EXPECT_NE(load(old).find("format version 1; this build reads versions 2 to 3"), std::string::npos) << load(old);
}

// FNV-1a, 64 bits: the frame's checksum, written out here so that the test builds a block of its own.
std::uint64_t fnv1a(const std::string& data) {
    std::uint64_t hash = 0xcbf29ce484222325ULL;
    for (unsigned char c : data) {
        hash ^= c;
        hash *= 0x100000001b3ULL;
    }
    return hash;
}

TEST_P(CheckpointIntegrity, AVersion2BlockLoadsWithTheFlowAtRestAndVersion3CarriesTheFlow) {
    // A version 3 block of a run with a flow: after the fluid, the body force and the walls' velocities (x, y), then the
    // record of the particles' own drags (its count, 0 here).
    Simulation s(GetParam(), Seed);
    s.integrator->setFluidBodyForce(Vec3(1.5, -0.25, 0.0));
    s.integrator->setWallVelocities(Vec3(0.125, 0.0, 0.0), Vec3(-0.5, 0.75, 0.0));
    s.integrator->step(Steps);
    std::stringstream out;
    s.context->createCheckpoint(out);
    const std::string full = out.str();
    const std::size_t tag = full.find("SELMCKPT");
    ASSERT_NE(tag, std::string::npos);
    std::uint32_t version;
    std::uint64_t size;
    std::memcpy(&version, &full[tag + 8], sizeof(version));
    std::memcpy(&size, &full[tag + 12], sizeof(size));
    EXPECT_EQ(version, 3u);
    const std::string payload = full.substr(tag + 20, size);
    const double flow[6] = {1.5, -0.25, 0.125, 0.0, -0.5, 0.75};
    const std::size_t noDrags = sizeof(std::uint64_t);
    EXPECT_EQ(payload.substr(payload.size() - noDrags - sizeof(flow), sizeof(flow)), std::string(reinterpret_cast<const char*>(flow), sizeof(flow)));
    EXPECT_EQ(payload.substr(payload.size() - noDrags), std::string(noDrags, '\0'));

    // Loaded into an integrator with another flow, the checkpoint's becomes the integrator's.
    Simulation target(GetParam(), 1);
    target.integrator->setFluidBodyForce(Vec3(9.0, 9.0, 0.0));
    std::stringstream in(full);
    target.context->loadCheckpoint(in);
    Vec3 lower, upper;
    target.integrator->getWallVelocities(lower, upper);
    EXPECT_EQ(target.integrator->getFluidBodyForce(), Vec3(1.5, -0.25, 0.0));
    EXPECT_EQ(lower, Vec3(0.125, 0.0, 0.0));
    EXPECT_EQ(upper, Vec3(-0.5, 0.75, 0.0));

    // The same block in version 2 (nothing after the fluid) loads with the flow at rest and the same fluid.
    const std::string old = payload.substr(0, payload.size() - noDrags - sizeof(flow));
    std::string block = full.substr(0, tag) + "SELMCKPT";
    const std::uint32_t two = 2;
    const std::uint64_t oldSize = old.size(), sum = fnv1a(old);
    block += std::string(reinterpret_cast<const char*>(&two), sizeof(two)) + std::string(reinterpret_cast<const char*>(&oldSize), sizeof(oldSize)) + old +
             std::string(reinterpret_cast<const char*>(&sum), sizeof(sum)) + full.substr(tag + 20 + size + sizeof(std::uint64_t));
    std::stringstream oldIn(block);
    target.context->loadCheckpoint(oldIn);
    target.integrator->getWallVelocities(lower, upper);
    EXPECT_EQ(target.integrator->getFluidBodyForce(), Vec3());
    EXPECT_EQ(lower, Vec3());
    EXPECT_EQ(upper, Vec3());
    std::vector<double> u, v, w, u0, v0, w0;
    target.integrator->getFluidVelocity(u, v, w);
    s.integrator->getFluidVelocity(u0, v0, w0);
    EXPECT_EQ(u, u0);
    EXPECT_EQ(w, w0);
}

TEST_P(CheckpointIntegrity, ATruncatedBlockIsRefused) {
    const std::size_t tag = checkpoint.find("SELM");
    ASSERT_NE(tag, std::string::npos);
    for (std::size_t length : {tag, tag + 5, tag + 12, tag + 30, tag + 200, checkpoint.size() - 9, checkpoint.size() - 1}) {
        const std::string message = load(checkpoint.substr(0, length));
        EXPECT_NE(message.find("truncated"), std::string::npos) << "length " << length << ": " << message;
    }
}

INSTANTIATE_TEST_SUITE_P(Platforms, CheckpointIntegrity, ::testing::ValuesIn(platformNames()));
