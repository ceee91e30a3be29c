#include "selm/Parallel.h"
#include <chrono>
#include <condition_variable>
#include <exception>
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
// A thread waiting on others: it spins a while, then yields (the one it waits on may have lost its core).
inline void backOff(unsigned spins) {
    if (spins < 4096)
        cpuRelax();
    else
        std::this_thread::yield();
}

// How long an idle worker spins before it sleeps: longer than the gaps between a step's loops, much shorter
// than OpenMM's force computation between steps.
constexpr std::chrono::microseconds SpinTime(200);

// Set while this thread executes a task of a team: a loop started from inside a loop (FFTW hands the threads of a
// threaded plan on to its sub-plans) runs serially on the thread that started it, instead of re-entering a team
// that is busy.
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
} // namespace

struct Parallel::Team {
    explicit Team(int numThreads) : remaining(0) {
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
        {
            std::lock_guard<std::mutex> lock(mutex);
            stop = true;
            generation.fetch_add(1);
        }
        wake.notify_all();
        for (std::thread& w : workers)
            w.join();
    }

    void run(Task& t) {
        publish(t);
        try {
            const InsideTask inside;
            t.execute(0);
        } catch (...) {
            record(std::current_exception());
        }
        waitForWorkers();
    }

    void startBackground(Task& t) {
        if (background.inner != nullptr)
            throw std::logic_error("Parallel: a background task was started while another runs on the team");
        background.inner = &t;
        publish(background);
    }

    void finishBackground() {
        if (background.inner == nullptr)
            return;
        helpUntilBackgroundDone();
        try {
            waitForWorkers();
        } catch (...) {
            background.inner = nullptr;
            throw;
        }
        background.inner = nullptr;
    }

    // Member 1 runs the background task; the others have nothing to do.
    struct OnFirstWorker : Task {
        void execute(int thread) override {
            if (thread == 1) {
                const Flag topLevel(backgroundTopLevel, true);
                inner->execute(0);
            }
        }
        Task* inner = nullptr;
    } background;

    // A loop of the background task: member 1 runs it, and the caller, once it waits in finishBackground(), takes
    // chunks of it as member 0. The loop returns when both are done with it. The other members do not help (they
    // would spin beside OpenMM's force threads): with more than two threads an overlapped loop runs narrower than
    // the team. What a helped chunk throws reaches the caller of finishBackground(), not this loop.
    void runOpenToCaller(Task& t) {
        {
            std::lock_guard<std::mutex> lock(helpMutex);
            helpable = &t;
            helpGeneration.fetch_add(1, std::memory_order_release);
        }
        std::exception_ptr thrown;
        try {
            const Flag nested(backgroundTopLevel, false);
            t.execute(1);
        } catch (...) {
            thrown = std::current_exception();
        }
        {
            std::lock_guard<std::mutex> lock(helpMutex);
            helpable = nullptr;
        }
        while (helpers.load(std::memory_order_acquire) > 0)
            cpuRelax();
        if (thrown)
            std::rethrow_exception(thrown);
    }

    // The caller's side: help with each loop the background task opens until the task is done.
    void helpUntilBackgroundDone() {
        unsigned long helped = 0;
        for (unsigned spins = 0; remaining.load(std::memory_order_acquire) > 0; spins++) {
            const unsigned long generation = helpGeneration.load(std::memory_order_acquire);
            Task* t = nullptr;
            if (generation != helped) {
                std::lock_guard<std::mutex> lock(helpMutex);
                t = helpable;
                helped = helpGeneration.load(std::memory_order_relaxed);
                if (t != nullptr)
                    helpers.fetch_add(1, std::memory_order_acq_rel);
            }
            if (t != nullptr) {
                try {
                    const InsideTask inside;
                    t->execute(0);
                } catch (...) {
                    record(std::current_exception());
                }
                helpers.fetch_sub(1, std::memory_order_release);
                spins = 0;
            } else {
                backOff(spins);
            }
        }
    }
    std::mutex helpMutex;
    Task* helpable = nullptr;  // guarded by helpMutex
    std::atomic<unsigned long> helpGeneration{0};
    std::atomic<int> helpers{0};

    void publish(Task& t) {
        task = &t;
        failure = nullptr;
        remaining.store((int) workers.size());
        // Seq-cst publication, then the sleepers check: a worker either sees the new generation before it sleeps
        // or is counted as a sleeper here (Dekker's pattern), so no wake-up is lost.
        generation.fetch_add(1);
        if (sleepers.load() > 0) {
            { std::lock_guard<std::mutex> lock(mutex); }
            wake.notify_all();
        }
    }

    void waitForWorkers() {
        for (unsigned spins = 0; remaining.load(std::memory_order_acquire) > 0; spins++)
            backOff(spins);
        if (failure) {
            std::exception_ptr e = failure;
            failure = nullptr;
            std::rethrow_exception(e);
        }
    }

    void work(int thread) {
        unsigned long seen = 0;  // the generation at construction: a loop run before this thread starts is not missed
        for (;;) {
            const auto start = std::chrono::steady_clock::now();
            for (unsigned spins = 0; generation.load(std::memory_order_acquire) == seen; spins++) {
                cpuRelax();
                if (spins % 64 == 63 && std::chrono::steady_clock::now() - start > SpinTime) {
                    std::unique_lock<std::mutex> lock(mutex);
                    sleepers.fetch_add(1);
                    wake.wait(lock, [&] { return generation.load() != seen; });
                    sleepers.fetch_sub(1);
                    break;
                }
            }
            seen = generation.load();
            if (stop)
                return;
            try {
                const InsideTask inside;
                task->execute(thread);
            } catch (...) {
                record(std::current_exception());
            }
            remaining.fetch_sub(1, std::memory_order_release);
        }
    }

    void record(std::exception_ptr e) {
        std::lock_guard<std::mutex> lock(failureMutex);
        if (!failure)
            failure = e;
    }

    std::vector<std::thread> workers;
    std::atomic<unsigned long> generation{0};
    std::atomic<int> remaining, sleepers{0};
    Task* task = nullptr;
    std::atomic<bool> stop{false};
    std::mutex mutex, failureMutex;
    std::condition_variable wake;
    std::exception_ptr failure;
};

Parallel::Parallel(int numThreads) : numThreads_(numThreads > 1 ? numThreads : 1) {
    if (numThreads_ > 1)
        team_ = std::make_unique<Team>(numThreads_);
}

Parallel::~Parallel() = default;

const Parallel& Parallel::serial() {
    static const Parallel instance(1);
    return instance;
}

void Parallel::run(Task& task) const {
    if (team_ && backgroundTopLevel) {
        team_->runOpenToCaller(task);
        return;
    }
    if (!team_ || insideTask || team_->background.inner != nullptr) {
        for (int t = 0; t < numThreads_; t++)
            task.execute(t);
        return;
    }
    team_->run(task);
}

void Parallel::startBackground(Task& task) const {
    if (!team_ || insideTask) {
        task.execute(0);
        return;
    }
    team_->startBackground(task);
}

void Parallel::finishBackground() const {
    if (team_)
        team_->finishBackground();
}

} // namespace SELM
