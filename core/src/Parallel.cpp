#include "selm/Parallel.h"
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

namespace SELM {

namespace {
inline void cpuRelax() {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#else
    std::this_thread::yield();
#endif
}

using Clock = std::chrono::steady_clock;

// How long an idle member spins for the next loop before it sleeps: longer than the gaps between a step's loops,
// much shorter than OpenMM's force computation between steps. A member that slept through a loop's start costs
// that loop nothing (the caller does not wait for it), only the chunks it would have taken.
constexpr std::chrono::microseconds SpinTime(50);
// How long a thread waiting for a chunk another member took spins before it sleeps: several chunks' time on a
// quiet host; a longer wait means the member lost its core.
constexpr std::chrono::microseconds WaitSpinTime(30);
// Spins between clock reads (a clock read costs about as much as a hundred pauses on a virtual machine).
constexpr unsigned SpinsPerClockRead = 64;

// Contention: the caller's waits for chunks, summed over windows of at least WindowTime; when they are more than
// ContendedShare of a window, the caller runs the loops alone for the next `serialLoops` loops, which doubles (up to
// MaxSerialLoops) each time the team is tried again and still waits that much, and returns to FirstSerialLoops after a
// window without such waits. A dense step has about a hundred loops, so these are about 10 and 1000 steps.
constexpr std::chrono::milliseconds WindowTime(20);
constexpr double ContendedShare = 0.25;
constexpr int ContendedWindowsInARow = 2;
constexpr std::uint64_t FirstSerialLoops = 1000, MaxSerialLoops = 100000;
// Loops between clock reads for the window.
constexpr unsigned LoopsPerWindowCheck = 32;

// Set while this thread executes a chunk of a loop or a background task's chunk: a loop started from inside a loop
// (FFTW hands the threads of a threaded plan on to its sub-plans) runs serially on the thread that started it, instead
// of re-entering a team that is busy.
thread_local bool insideTask = false;

struct InsideTask {
    InsideTask() : previous(insideTask) { insideTask = true; }
    ~InsideTask() { insideTask = previous; }
    bool previous;
};

// Set on the member that runs a background task while it is in the task's own code (not inside one of its loops):
// the loops it starts there are open to the caller of finishBackground(), who helps with them while it waits.
thread_local bool backgroundTopLevel = false;

struct Flag {
    Flag(bool& flag, bool value) : flag(flag), previous(flag) { flag = value; }
    ~Flag() { flag = previous; }
    bool& flag;
    bool previous;
};

// A thread's wait for a condition that other threads make true and then signal(): it spins for `spin`, then sleeps
// until signalled. The waiter announces itself before its last check and the signaller checks for it after making
// the condition true (both sequentially consistent: Dekker's pattern), so no wake-up is lost.
class Sleeper {
public:
    template <class Ready>
    void wait(const Ready& ready, std::chrono::microseconds spin) {
        Clock::time_point start;
        for (unsigned spins = 0; !ready(); spins++) {
            cpuRelax();
            if (spins % SpinsPerClockRead != SpinsPerClockRead - 1)
                continue;
            const Clock::time_point now = Clock::now();
            if (spins == SpinsPerClockRead - 1)
                start = now;
            else if (now - start > spin) {
                sleep(ready);
                return;
            }
        }
    }
    template <class Ready>
    void sleep(const Ready& ready) {
        std::unique_lock<std::mutex> lock(mutex_);
        sleepers_.fetch_add(1);
        wake_.wait(lock, ready);
        sleepers_.fetch_sub(1);
    }
    void signal() {
        if (sleepers_.load() > 0) {
            { std::lock_guard<std::mutex> lock(mutex_); }
            wake_.notify_all();
        }
    }

private:
    std::mutex mutex_;
    std::condition_variable wake_;
    std::atomic<int> sleepers_{0};
};

// First exception of a loop or task, rethrown to whoever waits for it.
class Failure {
public:
    void record(std::exception_ptr e) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (!failure_)
            failure_ = e;
    }
    void rethrow() {
        std::exception_ptr e;
        {
            std::lock_guard<std::mutex> lock(mutex_);
            e = failure_;
            failure_ = nullptr;
        }
        if (e)
            std::rethrow_exception(e);
    }

private:
    std::mutex mutex_;
    std::exception_ptr failure_;
};
} // namespace

// One driver's loops, handed out chunk by chunk: the driver publishes a loop (its chunk counter and its body), and
// it and any helper take chunks until they are spent; the loop is over when every chunk is done. A helper that reads
// the counter of a loop that is over fails to take a chunk from it; one that takes a chunk takes a chunk of the loop
// published now (it reads the body only after taking it, and the loop cannot end before that chunk is done).
struct Channel {
    // next chunk << 32 | chunks: taking a chunk is one compare-and-swap on it.
    std::atomic<std::uint64_t> counter{0};
    std::atomic<std::uint64_t> done{0};
    std::atomic<Parallel::Loop*> loop{nullptr};
    std::atomic<std::uint64_t> published{0};  // loops published so far: helpers wait for it to change
    Failure failure;
    Sleeper driverSleeper;  // the driver, waiting for the chunks helpers took

    static constexpr std::uint64_t MaxChunks = std::numeric_limits<std::uint32_t>::max();

    void publish(Parallel::Loop& l, std::size_t chunks) {
        if (chunks > MaxChunks)
            throw std::length_error("Parallel: a loop of more than 2^32 - 1 chunks");
        done.store(0, std::memory_order_relaxed);
        loop.store(&l, std::memory_order_relaxed);
        counter.store(chunks, std::memory_order_release);
        published.fetch_add(1);
    }

    // Takes and runs chunks of the loop published now until none is left; returns how many it ran.
    unsigned help(int thread) {
        unsigned ran = 0;
        std::uint64_t word = counter.load(std::memory_order_acquire);
        for (;;) {
            const std::uint64_t next = word >> 32, chunks = word & MaxChunks;
            if (next >= chunks)
                return ran;
            if (!counter.compare_exchange_weak(word, word + (std::uint64_t(1) << 32), std::memory_order_acq_rel, std::memory_order_acquire))
                continue;
            try {
                const InsideTask inside;
                loop.load(std::memory_order_acquire)->chunk((std::size_t) next, thread);
            } catch (...) {
                failure.record(std::current_exception());
            }
            ran++;
            if (done.fetch_add(1) + 1 == chunks)
                driverSleeper.signal();
            word = counter.load(std::memory_order_acquire);
        }
    }

    // The driver: publishes the loop, takes chunks, and waits for the chunks others took. Returns the time it waited
    // beyond a short spin (the waits a member's lost core causes), or zero.
    Clock::duration drive(Parallel::Loop& l, std::size_t chunks, int thread) {
        publish(l, chunks);
        return finish(chunks, thread);
    }
    Clock::duration finish(std::size_t chunks, int thread) {
        help(thread);
        Clock::duration waited{0};
        if (done.load(std::memory_order_acquire) < chunks) {
            // Spin briefly (the other member is finishing a chunk), then time the wait and sleep.
            for (unsigned spins = 0; spins < SpinsPerClockRead && done.load(std::memory_order_acquire) < chunks; spins++)
                cpuRelax();
            if (done.load(std::memory_order_acquire) < chunks) {
                const Clock::time_point start = Clock::now();
                driverSleeper.wait([&] { return done.load() >= chunks; }, WaitSpinTime);
                waited = Clock::now() - start;
            }
        }
        failure.rethrow();
        return waited;
    }
};

struct Parallel::Team {
    explicit Team(int numThreads) {
        try {
            for (int t = 1; t < numThreads; t++)
                workers.emplace_back([this, t] { work(t); });
        } catch (...) {
            stopWorkers();  // the threads already started must not outlive the team
            throw;
        }
    }
    ~Team() {
        // A background task still running uses the workers; it completes first (what it threw no longer matters).
        try {
            finishBackground();
        } catch (...) {
        }
        stopWorkers();
    }

    void stopWorkers() {
        stop.store(true);
        foreground.published.fetch_add(1);
        idle.signal();
        for (std::thread& w : workers)
            w.join();
    }

    // ---- the caller's loops, with the contention measure ----

    bool serialNow() const { return serialLeft > 0; }

    void run(Loop& loop, std::size_t chunks) {
        if (serialLeft > 0) {
            serialLeft--;
            runSerially(loop, chunks);
            if (serialLeft == 0)
                startWindow();
            return;
        }
        foreground.publish(loop, chunks);
        idle.signal();
        const Clock::duration waited = foreground.finish(chunks, 0);
        account(waited);
    }

    static void runSerially(Loop& loop, std::size_t chunks) {
        for (std::size_t c = 0; c < chunks; c++)
            loop.chunk(c, 0);
    }

    void startWindow() {
        windowStart = Clock::now();
        windowWaited = Clock::duration(0);
        windowLoops = 0;
    }

    void account(Clock::duration waited) {
        windowWaited += waited;
        if (++windowLoops % LoopsPerWindowCheck != 0 && waited < WindowTime)
            return;
        const Clock::duration elapsed = Clock::now() - windowStart;
        if (elapsed < WindowTime)
            return;
        if (windowWaited > ContendedShare * elapsed && ++contendedInARow < ContendedWindowsInARow) {
            startWindow();
        } else if (windowWaited > ContendedShare * elapsed) {
            contendedInARow = 0;
            serialLeft = serialLoops;
            serialLoops = std::min(MaxSerialLoops, 2 * serialLoops);
        } else {
            contendedInARow = 0;
            serialLoops = FirstSerialLoops;
            startWindow();
        }
    }

    // ---- the background task ----

    void startBackground(Task& t) {
        if (background.active)
            throw std::logic_error("Parallel: a background task was started while another runs on the team");
        background.active = true;
        background.loopsBeforeStart = background.loops.published.load();
        background.finished.store(false);
        background.pending.store(&t);
        foreground.published.fetch_add(1);  // wakes member 1, which takes the task
        idle.signal();
    }

    bool backgroundActive() const { return background.active; }

    void finishBackground() {
        if (!background.active)
            return;
        // Until member 1 takes the task, the caller waits for a member that lost its core or overslept: that counts
        // as a wait for a member (the task still runs there, where its loops expect it).
        Clock::time_point untakenSince = (background.pending.load() != nullptr ? Clock::now() : Clock::time_point());
        // Help with each loop the background task opens until the task is done, the one it opened before the caller
        // came here too (help() takes nothing from a loop whose chunks are all taken, so a finished one is safe).
        std::uint64_t helped = background.loopsBeforeStart;
        for (unsigned spins = 0; !background.finished.load(std::memory_order_acquire); spins++) {
            if (untakenSince != Clock::time_point() && background.pending.load() == nullptr) {
                account(Clock::now() - untakenSince);
                untakenSince = Clock::time_point();
            }
            const std::uint64_t published = background.loops.published.load(std::memory_order_acquire);
            if (published != helped) {
                helped = published;
                background.loops.help(0);
                spins = 0;
                continue;
            }
            cpuRelax();
            if (spins > 4096) {
                background.callerSleeper.wait([&] { return background.finished.load() || background.loops.published.load() != helped; },
                                              WaitSpinTime);
                spins = 0;
            }
        }
        background.active = false;
        background.failure.rethrow();
    }

    // A loop of the background task, on member 1; the caller, once it waits in finishBackground(), takes chunks of it as
    // member 0. The other members do not help (they would spin beside OpenMM's force threads): with more than two
    // threads an overlapped loop runs narrower than the team.
    void runInBackground(Loop& loop, std::size_t chunks) {
        background.loops.publish(loop, chunks);
        background.callerSleeper.signal();
        const Flag nested(backgroundTopLevel, false);
        background.loops.finish(chunks, 1);
    }

    void runBackgroundTask(Task& t) {
        try {
            const Flag topLevel(backgroundTopLevel, true);
            t.execute(0);
        } catch (...) {
            background.failure.record(std::current_exception());
        }
        background.finished.store(true);
        background.callerSleeper.signal();
    }

    // ---- regions (forMembers) ----

    // Thrown at a barrier of a region that a member left by an exception, to release the others.
    struct RegionAborted {};

    void runRegion(Region& r) {
        if (serialLeft > 0) {
            serialLeft--;
            const Member solo(nullptr, 0, 1);
            r.run(solo);
            if (serialLeft == 0)
                startWindow();
            return;
        }
        region.body.store(&r, std::memory_order_relaxed);
        region.finished.store(0, std::memory_order_relaxed);
        region.aborted.store(false, std::memory_order_relaxed);
        region.arrived.store(0, std::memory_order_relaxed);  // a region left by an exception may have left members counted
        region.callerWaited = Clock::duration(0);
        region.sequence.fetch_add(1);
        foreground.published.fetch_add(1);
        idle.signal();
        runMember(0);
        // Join: every member must have left the body (a member's thread runs every region, in order).
        Clock::duration waited{0};
        const int others = (int) workers.size();
        if (region.finished.load(std::memory_order_acquire) < others) {
            const Clock::time_point start = Clock::now();
            region.callerSleeper.wait([&] { return region.finished.load() >= others; }, WaitSpinTime);
            waited = Clock::now() - start;
        }
        account(waited + region.callerWaited);
        region.failure.rethrow();
    }

    void runMember(int member) {
        try {
            const InsideTask inside;
            region.body.load(std::memory_order_acquire)->run(Member(owner, member, (int) workers.size() + 1));
        } catch (const RegionAborted&) {
        } catch (...) {
            region.failure.record(std::current_exception());
            region.aborted.store(true);
            region.barrierSleeper.signal();
        }
    }

    void joinRegion(int member) {
        runMember(member);
        if (region.finished.fetch_add(1) + 1 == (int) workers.size())
            region.callerSleeper.signal();
    }

    void barrier(int member) {
        const int count = (int) workers.size() + 1;
        if (region.aborted.load(std::memory_order_relaxed))
            throw RegionAborted();
        const std::uint64_t generation = region.barrierGeneration.load(std::memory_order_acquire);
        if (region.arrived.fetch_add(1, std::memory_order_acq_rel) + 1 == count) {
            region.arrived.store(0, std::memory_order_relaxed);
            region.barrierGeneration.fetch_add(1);
            region.barrierSleeper.signal();
            return;
        }
        auto passed = [&] { return region.barrierGeneration.load() != generation || region.aborted.load(); };
        for (unsigned spins = 0; spins < SpinsPerClockRead && !passed(); spins++)
            cpuRelax();
        if (!passed()) {
            const Clock::time_point start = Clock::now();
            region.barrierSleeper.wait(passed, WaitSpinTime);
            if (member == 0)
                region.callerWaited += Clock::now() - start;
        }
        if (region.barrierGeneration.load() == generation)
            throw RegionAborted();
    }

    struct RegionState {
        std::atomic<Region*> body{nullptr};
        std::atomic<std::uint64_t> sequence{0};  // regions started: the members wait for it to change
        std::atomic<int> finished{0};            // the other members that have left the body
        std::atomic<int> arrived{0};             // members at the barrier
        std::atomic<std::uint64_t> barrierGeneration{0};
        std::atomic<bool> aborted{false};
        Sleeper callerSleeper, barrierSleeper;
        Clock::duration callerWaited{0};  // the caller's waits at barriers (the caller's)
        Failure failure;
    } region;
    const Parallel* owner = nullptr;

    // ---- the members ----

    void work(int thread) {
        std::uint64_t seen = 0;  // loops published before this thread started are over by the time it looks
        std::uint64_t seenRegions = 0;  // likewise regions (each waits for every member)
        for (;;) {
            idle.wait([&] { return foreground.published.load() != seen; }, SpinTime);
            seen = foreground.published.load();
            if (stop.load())
                return;
            const std::uint64_t regions = region.sequence.load();
            if (regions != seenRegions) {
                seenRegions = regions;
                joinRegion(thread);
                continue;
            }
            if (thread == 1)
                if (Task* t = background.pending.exchange(nullptr)) {
                    runBackgroundTask(*t);
                    continue;
                }
            foreground.help(thread);
        }
    }

    std::vector<std::thread> workers;
    std::atomic<bool> stop{false};
    Channel foreground;
    Sleeper idle;  // members waiting for the next loop

    struct Background {
        bool active = false;                  // started and not yet finished (the caller's)
        std::atomic<Task*> pending{nullptr};  // started and not yet taken: member 1 or the caller takes it
        std::atomic<bool> finished{false};    // member 1 has run it
        Channel loops;
        std::uint64_t loopsBeforeStart = 0;  // loops.published when the task was started (the caller's)
        Sleeper callerSleeper;  // the caller in finishBackground
        Failure failure;
    } background;

    // The contention measure (touched by the caller only).
    Clock::time_point windowStart = Clock::now();
    Clock::duration windowWaited{0};
    std::uint64_t windowLoops = 0, serialLeft = 0, serialLoops = FirstSerialLoops;
    int contendedInARow = 0;
};

Parallel::Parallel(int numThreads) : numThreads_(numThreads > 1 ? numThreads : 1) {
    if (numThreads_ > 1) {
        team_ = std::make_unique<Team>(numThreads_);
        team_->owner = this;
    }
}

Parallel::~Parallel() = default;

const Parallel& Parallel::serial() {
    static const Parallel instance(1);
    return instance;
}

void Parallel::runLoop(Loop& loop, std::size_t chunks) const {
    if (team_ && backgroundTopLevel) {
        team_->runInBackground(loop, chunks);
        return;
    }
    if (!team_ || insideTask || team_->backgroundActive()) {
        Team::runSerially(loop, chunks);
        return;
    }
    team_->run(loop, chunks);
}

void Parallel::startBackground(Task& task) const {
    if (!team_ || insideTask || team_->serialNow()) {
        task.execute(0);
        return;
    }
    team_->startBackground(task);
}

void Parallel::finishBackground() const {
    if (team_)
        team_->finishBackground();
}

bool Parallel::contended() const { return team_ && !insideTask && !backgroundTopLevel && team_->serialNow(); }

bool Parallel::regionsRunOnTeamNow() const { return team_ && regionsRunOnTeam() && !team_->serialNow(); }

bool Parallel::regionsRunOnTeam() const { return !insideTask && !backgroundTopLevel && !team_->backgroundActive(); }

void Parallel::runRegion(Region& region) const { team_->runRegion(region); }

void Parallel::barrier(int member) const { team_->barrier(member); }

} // namespace SELM
