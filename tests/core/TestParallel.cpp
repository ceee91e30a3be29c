// The thread team every parallel loop of the core runs on: each index once, in fixed chunks handed out to the members;
// exceptions reach the caller; workers that went to sleep between loops are woken (no lost wake-up); loops
// started inside loops run serially; FFTW's threaded plans, run on the team, give the serial transforms' results; a
// background task runs beside the caller, whose loops meanwhile run serially on it with the usual chunks, and the
// caller helps with the task's loops once it waits for it; a region (forMembers) runs each member once with barriers
// that order their writes, passes a member's exception to the caller, and runs solo inside a loop.
#include "selm/ChannelTransforms.h"
#include "selm/Parallel.h"
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <gtest/gtest.h>
#include <stdexcept>
#include <map>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

using namespace SELM;

TEST(Parallel, CoversEveryIndexOnceInContiguousRanges) {
    // forRange: the fixed chunks n c / C to n (c + 1) / C, C = min(n, ChunksPerThread x threads), each once, on some
    // member of the team (whichever takes it).
    for (int threads : {1, 2, 3}) {
        const Parallel team(threads);
        for (std::size_t n : {0, 1, 2, 5, 1000}) {
            std::vector<int> hits(n, 0), chunkOf(n, -1), threadOf(n, -1);
            std::atomic<int> calls(0);
            team.forRange(n, [&](std::size_t begin, std::size_t end, int thread) {
                calls++;
                for (std::size_t i = begin; i < end; i++) {
                    hits[i]++;
                    chunkOf[i] = (int) begin;
                    threadOf[i] = thread;
                }
            });
            const std::size_t chunks = (threads == 1 || n < 2 ? 1 : std::min(n, (std::size_t) (Parallel::ChunksPerThread * threads)));
            EXPECT_EQ(calls.load(), (int) (n == 0 ? 1 : chunks));
            for (std::size_t c = 0; c < chunks; c++) {
                const std::size_t begin = n * c / chunks, end = n * (c + 1) / chunks;
                for (std::size_t i = begin; i < end; i++) {
                    EXPECT_EQ(hits[i], 1);
                    EXPECT_EQ(chunkOf[i], (int) begin) << "index " << i << " of " << n;
                    EXPECT_TRUE(threadOf[i] >= 0 && threadOf[i] < threads);
                }
            }
            std::vector<std::atomic<int>> items(n);
            team.forEachItem(n, [&](std::size_t i, int) { items[i]++; });
            for (std::size_t i = 0; i < n; i++)
                EXPECT_EQ(items[i].load(), 1);
        }
    }
}

TEST(Parallel, ExceptionsReachTheCaller) {
    const Parallel team(2);
    for (int thrower : {0, 1}) {
        // Each member holds its first chunk until the other has taken one, so both run chunks (a fast worker could
        // otherwise take every chunk before the caller takes its first).
        std::atomic<bool> callerRan(false), workerRan(false);
        EXPECT_THROW(team.forRange(10, [&](std::size_t, std::size_t, int thread) {
            std::atomic<bool>& mine = (thread == 0 ? callerRan : workerRan);
            std::atomic<bool>& other = (thread == 0 ? workerRan : callerRan);
            mine = true;
            while (!other)
                std::this_thread::yield();
            if (thread == thrower)
                throw std::runtime_error("in the loop");
        }),
                     std::runtime_error);
        // The team is usable afterwards.
        std::atomic<int> sum(0);
        team.forRange(10, [&](std::size_t begin, std::size_t end, int) { sum += (int) (end - begin); });
        EXPECT_EQ(sum.load(), 10);
    }
}

TEST(Parallel, WakesWorkersThatWentToSleep) {
    const Parallel team(2);
    std::atomic<int> calls(0);
    for (int round = 0; round < 200; round++) {
        if (round % 2 == 0)
            std::this_thread::sleep_for(std::chrono::microseconds(400));  // longer than the workers spin
        team.forRange(2, [&](std::size_t begin, std::size_t end, int) { calls += (int) (end - begin); });
    }
    EXPECT_EQ(calls.load(), 400);
}

TEST(Parallel, LoopsInsideLoopsRunSerially) {
    // Each member of a three-thread team starts a loop of its own on the same team (FFTW's threaded plans hand
    // their threads on to sub-plans like this); every inner index runs once per outer member.
    const Parallel team(3);
    for (int round = 0; round < 200; round++) {
        std::vector<std::atomic<int>> hits(3 * 17);
        team.forRange(3, [&](std::size_t begin, std::size_t end, int) {
            for (std::size_t outer = begin; outer < end; outer++)
                team.forEachItem(17, [&](std::size_t i, int) { hits[outer * 17 + i]++; });
        });
        for (std::size_t i = 0; i < hits.size(); i++)
            ASSERT_EQ(hits[i].load(), 1) << "round " << round << ", index " << i;
    }
}

TEST(Parallel, FftwThreadedPlansOnTheTeamMatchSerialOnes) {
    // 2 threads on the paper's grid; 3 threads on grids whose threaded plans nest loops.
    for (const auto& [g, threads] : {std::pair<ChannelGrid, int>(ChannelGrid(60, 30, 20, 1.0), 2), {ChannelGrid(8, 8, 4, 1.0), 3},
                                     {ChannelGrid(48, 48, 24, 1.0), 3}}) {
        const Parallel team(threads);
        ChannelTransforms serial(g), threaded(g, ChannelTransforms::Planning::Deterministic, team);
        for (int length : {g.nz, g.nz - 1}) {
            GridArray in(g.numColumns() * length);
            for (std::size_t i = 0; i < in.size(); i++)
                in[i] = std::sin(0.37 * i) + 0.1 * std::cos(1.3 * i);
            SpectralArray a = serial.makeSpectrum(length), b = threaded.makeSpectrum(length);
            serial.forwardXY(length, in.data(), a.data());
            for (int repeat = 0; repeat < 50; repeat++) {
                threaded.forwardXY(length, in.data(), b.data());
                double err = 0.0, scale = 0.0;
                for (std::size_t i = 0; i < a.size(); i++) {
                    err = std::max(err, std::abs(a[i] - b[i]));
                    scale = std::max(scale, std::abs(a[i]));
                }
                ASSERT_LT(err, 1e-12 * scale) << g.nx << "x" << g.ny << "x" << g.nz << ", column length " << length;
            }
        }
    }
}

namespace {
// The loop the caller and the background task both run: which threads ran its chunks, and where the chunks start.
struct LoopRecord {
    std::set<std::thread::id> threads;
    std::set<std::size_t> chunkStarts;
    std::mutex mutex;
};

void recordedLoop(const Parallel& team, LoopRecord& record) {
    team.forRange(100, [&](std::size_t begin, std::size_t, int) {
        std::lock_guard<std::mutex> lock(record.mutex);
        record.threads.insert(std::this_thread::get_id());
        record.chunkStarts.insert(begin);
    });
}

std::set<std::size_t> expectedChunkStarts(int threads) {
    std::set<std::size_t> starts;
    const std::size_t chunks = (threads == 1 ? 1 : (std::size_t) (Parallel::ChunksPerThread * threads));
    for (std::size_t c = 0; c < chunks; c++)
        starts.insert(100 * c / chunks);
    return starts;
}

struct WaitForCaller : Parallel::Task {
    // Returns once the caller has said so (or after 10 s: then `sawCaller` stays false instead of the test hanging).
    void execute(int) override {
        ranOn = std::this_thread::get_id();
        recordedLoop(*team, loop);
        const auto start = std::chrono::steady_clock::now();
        while (!callerWent && std::chrono::steady_clock::now() - start < std::chrono::seconds(10))
            std::this_thread::yield();
        sawCaller = callerWent.load();
        if (fail)
            throw std::runtime_error("in the background");
    }
    const Parallel* team = nullptr;
    std::atomic<bool> callerWent{false};
    bool sawCaller = false, fail = false;
    std::thread::id ranOn;
    LoopRecord loop;
};
} // namespace

TEST(Parallel, BackgroundTaskRunsBesideTheCaller) {
    for (int threads : {2, 3}) {
        const Parallel team(threads);
        for (bool fail : {false, true}) {
            WaitForCaller task;
            task.team = &team;
            task.fail = fail;
            team.startBackground(task);
            // The caller goes on while the task waits for it; its loops run serially here, in the usual chunks.
            LoopRecord callerLoop;
            recordedLoop(team, callerLoop);
            task.callerWent = true;
            if (fail)
                EXPECT_THROW(team.finishBackground(), std::runtime_error);
            else
                team.finishBackground();
            EXPECT_TRUE(task.sawCaller) << threads << " threads";
            EXPECT_NE(task.ranOn, std::this_thread::get_id());
            EXPECT_EQ(callerLoop.threads, std::set<std::thread::id>{std::this_thread::get_id()});
            EXPECT_EQ(callerLoop.chunkStarts, expectedChunkStarts(threads));
            // The task's own loop ran on its thread, and on the caller's if the caller reached finishBackground() in time.
            for (std::thread::id id : task.loop.threads)
                EXPECT_TRUE(id == task.ranOn || id == std::this_thread::get_id());
            EXPECT_EQ(task.loop.chunkStarts, expectedChunkStarts(threads));
            team.finishBackground();  // nothing left to wait for
            // The whole team runs loops again.
            LoopRecord after;
            for (int round = 0; round < 100 && after.threads.size() < 2; round++)
                team.forRange(100, [&](std::size_t begin, std::size_t, int) {
                    std::this_thread::sleep_for(std::chrono::microseconds(50));
                    std::lock_guard<std::mutex> lock(after.mutex);
                    after.threads.insert(std::this_thread::get_id());
                });
            EXPECT_GE(after.threads.size(), 2u);
        }
    }
}

TEST(Parallel, BackgroundTaskWithoutWorkersRunsAtOnce) {
    const Parallel serial(1);
    WaitForCaller task;
    task.team = &serial;
    task.callerWent = true;
    serial.startBackground(task);
    EXPECT_EQ(task.ranOn, std::this_thread::get_id());
    EXPECT_TRUE(task.sawCaller);
    serial.finishBackground();
}

namespace {
struct SlowLoop : Parallel::Task {
    // One loop of slow chunks: the caller, waiting in finishBackground(), takes some of them.
    void execute(int) override {
        ranOn = std::this_thread::get_id();
        team->forRange(1000, [&](std::size_t begin, std::size_t end, int thread) {
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
            std::lock_guard<std::mutex> lock(loop.mutex);
            for (std::size_t i = begin; i < end; i++)
                hits[i]++;
            loop.threads.insert(std::this_thread::get_id());
            loop.chunkStarts.insert(begin);
            memberOf[std::this_thread::get_id()] = thread;
        });
    }
    const Parallel* team = nullptr;
    std::thread::id ranOn;
    LoopRecord loop;
    std::vector<int> hits = std::vector<int>(1000, 0);
    std::map<std::thread::id, int> memberOf;
};
} // namespace

TEST(Parallel, TheCallerHelpsWithTheBackgroundTasksLoops) {
    for (int threads : {2, 3}) {
        const Parallel team(threads);
        SlowLoop task;
        task.team = &team;
        team.startBackground(task);
        team.finishBackground();
        EXPECT_EQ(task.loop.threads, (std::set<std::thread::id>{task.ranOn, std::this_thread::get_id()})) << threads << " threads";
        EXPECT_EQ(task.memberOf[std::this_thread::get_id()], 0);  // the caller as member 0, the task's thread as member 1
        EXPECT_EQ(task.memberOf[task.ranOn], 1);
        std::set<std::size_t> starts;
        const std::size_t chunks = (std::size_t) (Parallel::ChunksPerThread * threads);
        for (std::size_t c = 0; c < chunks; c++)
            starts.insert(1000 * c / chunks);
        EXPECT_EQ(task.loop.chunkStarts, starts);
        for (int h : task.hits)
            ASSERT_EQ(h, 1);
    }
}

TEST(Parallel, RegionsRunEveryMemberOnceAndBarriersOrderTheirWrites) {
    // Each member writes its slot, passes a barrier, reads every slot, passes another, and the next pass overwrites:
    // any member that passed a barrier early would read a stale value.
    const Parallel team(3);
    std::vector<int> slots(3, -1);
    std::atomic<int> wrong(0), calls(0);
    for (int round = 0; round < 500; round++) {
        if (round % 50 == 0)
            std::this_thread::sleep_for(std::chrono::microseconds(400));  // the workers asleep at the region's start
        team.forMembers([&](const Parallel::Member& m) {
            calls++;
            if (m.count() != 3)
                return;  // a solo run (contended() may hold on a loaded host): nothing to order
            for (int pass = 0; pass < 3; pass++) {
                slots[m.index()] = 10 * round + pass;
                m.barrier();
                for (int v : slots)
                    if (v != 10 * round + pass)
                        wrong++;
                m.barrier();
            }
        });
    }
    EXPECT_EQ(wrong.load(), 0);
    EXPECT_GE(calls.load(), 500);
}

TEST(Parallel, RegionsShareEachMembersWorkWhateverTheCount) {
    // Member::share covers [0, n) in contiguous pieces aligned as asked, for a team and for a solo run.
    for (int count : {1, 2, 3, 7})
        for (std::size_t n : {0, 1, 5, 64, 1001}) {
            std::size_t next = 0;
            for (int index = 0; index < count; index++) {
                const auto share = Parallel::Member(nullptr, index, count).share(n, 4);
                EXPECT_EQ(share.first, next);
                EXPECT_TRUE(share.first == n || share.first % 4 == 0);
                next = share.second;
            }
            EXPECT_EQ(next, n);
        }
}

TEST(Parallel, ARegionsExceptionReachesTheCallerAndReleasesTheOthers) {
    const Parallel team(2);
    for (int thrower : {0, 1}) {
        EXPECT_THROW(team.forMembers([&](const Parallel::Member& m) {
            if (m.index() == thrower || m.count() == 1)
                throw std::runtime_error("in the region");
            m.barrier();  // the other member waits here for the thrower, which never comes
            m.barrier();
        }),
                     std::runtime_error);
        std::atomic<int> calls(0);
        team.forMembers([&](const Parallel::Member& m) {
            m.barrier();
            calls += (m.count() == 1 ? 2 : 1);
        });
        EXPECT_EQ(calls.load(), 2);
    }
}

TEST(Parallel, RegionsInsideLoopsRunSolo) {
    const Parallel team(2);
    std::atomic<int> soloRuns(0);
    team.forRange(2, [&](std::size_t begin, std::size_t end, int) {
        for (std::size_t i = begin; i < end; i++)
            team.forMembers([&](const Parallel::Member& m) {
                m.barrier();  // does nothing for a solo run
                if (m.count() == 1 && m.index() == 0)
                    soloRuns++;
            });
    });
    EXPECT_EQ(soloRuns.load(), 2);
}
