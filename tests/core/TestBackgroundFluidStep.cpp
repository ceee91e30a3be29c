// The fluid step left running in the background (Execution::fluidOverlap, the CPU kernel on two or more
// threads) gives the same bits as the fluid step run in turn: over steps, through checkpoints, and when a step
// fails while the previous fluid step still runs.
#include "selm/HostChannelDynamics.h"
#include "selm/Error.h"
#include <gtest/gtest.h>
#include <random>
#include <sstream>

using namespace SELM;
using OpenMM::Vec3;

namespace {

struct Dynamics {
    explicit Dynamics(bool overlap) : dynamics(parameters(), std::vector<double>(120, 19200.0), 5, execution(overlap)) {
        std::mt19937 rng(8);
        std::uniform_real_distribution<double> uniform(0, 1);
        const ChannelGrid& g = dynamics.parameters().grid;
        x.resize(120);
        for (Vec3& r : x)
            r = Vec3(g.nx * g.h * uniform(rng), g.ny * g.h * uniform(rng), 2 * g.h + (g.nz - 4) * g.h * uniform(rng));
        v.assign(120, Vec3());
        f.assign(120, Vec3(1.0, -2.0, 0.5));
    }
    static ChannelParameters parameters() {
        ChannelParameters p;
        p.grid = ChannelGrid(48, 32, 16, 1.0);  // a fluid step long enough (about 1 ms) for a read that does not wait to see it half done
        p.timeStep = 0.1;
        p.drag = 5.676e4;
        return p;
    }
    static Execution execution(bool overlap) {
        Execution e;
        e.threads = 2;
        e.fluidOverlap = (overlap ? FluidOverlap::Always : FluidOverlap::Never);
        return e;
    }
    void steps(int n) {
        for (int s = 0; s < n; s++)
            dynamics.step(x, v, f);
    }
    std::string checkpoint() const {
        std::ostringstream out;
        dynamics.writeCheckpoint(out);
        return out.str();
    }
    HostChannelDynamics dynamics;
    std::vector<Vec3> x, v, f;
};

} // namespace

TEST(BackgroundFluidStep, GivesTheSameBitsAsTheFluidStepInTurn) {
    // Each read follows the overlapped steps at once, while their last fluid step may still run: it must wait.
    Dynamics overlapped(true), inTurn(false);
    inTurn.steps(10);
    overlapped.steps(10);
    const std::string checkpoint = overlapped.checkpoint();  // before anything else can give the fluid step time
    EXPECT_EQ(checkpoint, inTurn.checkpoint());
    inTurn.steps(15);
    overlapped.steps(15);
    const double energy = overlapped.dynamics.fluidKineticEnergy();
    EXPECT_EQ(energy, inTurn.dynamics.fluidKineticEnergy());
    EXPECT_EQ(overlapped.x, inTurn.x);
    EXPECT_EQ(overlapped.v, inTurn.v);
    for (int c = 0; c < 3; c++)
        EXPECT_EQ(overlapped.dynamics.fluidVelocity()[c], inTurn.dynamics.fluidVelocity()[c]);
    EXPECT_EQ(overlapped.dynamics.profile().steps, 25u);
    EXPECT_GT(overlapped.dynamics.profile().overlapped, 0.0);  // the fluid steps did run in the background
    EXPECT_EQ(inTurn.dynamics.profile().overlapped, 0.0);
}

TEST(BackgroundFluidStep, AFailedStepLeavesTheFluidStepThatRanComplete) {
    Dynamics overlapped(true), inTurn(false);
    inTurn.steps(3);
    overlapped.steps(3);
    // The next step finds a particle through the wall and stops before its exchange, while the previous step's
    // fluid step may still be running.
    overlapped.x[7][2] = inTurn.x[7][2] = -0.5;
    EXPECT_THROW(inTurn.steps(1), SELM::Error);
    EXPECT_THROW(overlapped.steps(1), SELM::Error);
    const std::string checkpoint = overlapped.checkpoint();
    EXPECT_EQ(checkpoint, inTurn.checkpoint());
}
