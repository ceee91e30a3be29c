// The CPU kernel's team is never larger than the CPUs the process may use (affinity mask, cgroup quota); asking for
// more gives one warning per Context. (Speed is in bench/bench_scenes.py --threads-above-cores, not here.)
#include "../reference/SELMTestSystems.h"
#include "selm/AvailableCpus.h"
#include <gtest/gtest.h>
#include <sched.h>

using namespace SELM;
using namespace SELM::Test;

namespace {

// Restricts the calling thread (and the threads it starts) to the first CPU of its mask while in scope.
struct OneCpu {
    OneCpu() {
        EXPECT_EQ(sched_getaffinity(0, sizeof(original), &original), 0);
        int first = 0;
        while (!CPU_ISSET(first, &original))
            first++;
        cpu_set_t one;
        CPU_ZERO(&one);
        CPU_SET(first, &one);
        EXPECT_EQ(sched_setaffinity(0, sizeof(one), &one), 0);
    }
    ~OneCpu() { sched_setaffinity(0, sizeof(original), &original); }
    cpu_set_t original;
};

// The team size of a CPU Context asked for the given Threads, and what its creation wrote to stderr.
std::pair<int, std::string> teamOf(int threads) {
    loadPlugins();
    const Channel channel{8, 8, 4, 1.0};
    auto system = trappedParticles(channel, {OpenMM::Vec3(4, 4, 2)}, 2000.0, 300.0);
    auto integrator = waterIntegrator(channel, 0.5, 2e4);
    testing::internal::CaptureStderr();
    OpenMM::Context context(*system, *integrator, OpenMM::Platform::getPlatformByName("CPU"), {{"Threads", std::to_string(threads)}});
    const std::string written = testing::internal::GetCapturedStderr();
    context.setPositions({OpenMM::Vec3(4, 4, 2)});
    integrator->step(2);
    return {(int) integrator->getStepProfile()["threads"], written};
}

std::size_t count(const std::string& text, const std::string& what) {
    std::size_t n = 0;
    for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1))
        n++;
    return n;
}

} // namespace

TEST(AvailableCpus, HonoursARestrictedAffinityMask) {
    cpu_set_t mask;
    ASSERT_EQ(sched_getaffinity(0, sizeof(mask), &mask), 0);
    EXPECT_GE(availableCpus(), 1);
    EXPECT_LE(availableCpus(), CPU_COUNT(&mask));
    const OneCpu one;
    EXPECT_EQ(availableCpus(), 1);
}

TEST(AvailableCpus, ReadsTheCgroupQuota) {
    EXPECT_EQ(cpusOfCpuMax("max 100000\n"), 0);
    EXPECT_EQ(cpusOfCpuMax("200000 100000\n"), 2);
    EXPECT_EQ(cpusOfCpuMax("150000 100000\n"), 2);  // 1.5 CPUs of time: two threads can use it
    EXPECT_EQ(cpusOfCpuMax("50000 100000"), 1);
    EXPECT_EQ(cpusOfCpuMax(""), 0);
    EXPECT_EQ(cpusOfCpuMax("12x 100000"), 0);
    EXPECT_EQ(cpusOfCfsQuota("-1\n", "100000\n"), 0);
    EXPECT_EQ(cpusOfCfsQuota("300000\n", "100000\n"), 3);
    EXPECT_EQ(cpusOfCfsQuota("", ""), 0);
}

TEST(CpuKernelThreads, MoreThreadsThanCpusAreCappedWithOneWarning) {
    const OneCpu one;
    const auto [team, written] = teamOf(4);
    EXPECT_EQ(team, 1);
    EXPECT_EQ(count(written, "SELMChannelIntegrator: the CPU platform's Threads = 4 is more than the 1 CPU(s) this process may use; "
                             "the integrator runs on 1 thread(s)"), 1u)
        << written;
    EXPECT_EQ(count(written, "\n"), 1u) << written;  // one line
}

TEST(CpuKernelThreads, AsManyThreadsAsCpusAreKeptWithoutAWarning) {
    {
        const OneCpu one;
        const auto [team, written] = teamOf(1);
        EXPECT_EQ(team, 1);
        EXPECT_EQ(written, "");
    }
    const int cpus = availableCpus();
    const auto [team, written] = teamOf(cpus);
    EXPECT_EQ(team, cpus);
    EXPECT_EQ(written, "");
}
