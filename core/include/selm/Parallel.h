#ifndef SELM_PARALLEL_H_
#define SELM_PARALLEL_H_

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <memory>

namespace SELM {

/**
 * Loops of the numerics core over a team of threads, or serially. Work is split into fixed contiguous chunks
 * that the members take as they come free; loops whose results must not depend on the thread count write
 * disjoint outputs (no reductions across threads, or reductions over fixed blocks added in order). The loop
 * bodies are passed by reference (templates, no std::function), so a parallel loop allocates nothing.
 *
 * A step runs some 100 short parallel loops (several per conjugate-gradient iteration, each tens of
 * microseconds of work). OpenMM's ThreadPool hands work over through a condition variable, which on a
 * virtual machine costs more than such loops gain (BenchCore's ThreadPoolHandOff against TeamHandOff,
 * bench/results/design_choices.md). This team's workers wait for the next loop spinning for a short while and
 * then sleep, so that between steps, while OpenMM computes forces on its own threads, they take no core. The
 * calling thread is member 0 of the team.
 * One thread at a time starts loops on a team (while a background task runs, its member and the caller may both
 * start loops: the caller's run serially, see startBackground). A loop started from inside a loop body (FFTW's
 * threaded plans do this) runs serially, all its chunks on the calling thread under the members' indices, so its
 * body must not use the thread index for per-thread scratch that the outer loop uses too.
 */
class Parallel {
public:
    explicit Parallel(int numThreads = 1);
    ~Parallel();
    Parallel(const Parallel&) = delete;
    Parallel& operator=(const Parallel&) = delete;

    int numThreads() const { return numThreads_; }

    /**
     * body(begin, end, thread) over contiguous chunks of [0, n) that cover it, ChunksPerThread per thread, handed
     * out one at a time: the cores of a shared host do not run at the same speed, and a fixed share per thread
     * would wait on the slowest. The chunks do not depend on which thread takes them.
     */
    template <class Body>
    void forRange(std::size_t n, const Body& body) const {
        if (!team_ || n < 2) {
            body(std::size_t(0), n, 0);
            return;
        }
        RangeTask<Body> task(n, std::min(n, (std::size_t) (ChunksPerThread * numThreads_)), body);
        run(task);
    }
    static constexpr int ChunksPerThread = 4;

    /** body(item, thread) for items handed out one at a time (uneven work). */
    template <class Body>
    void forEachItem(std::size_t n, const Body& body) const {
        if (!team_ || n < 2) {
            for (std::size_t i = 0; i < n; i++)
                body(i, 0);
            return;
        }
        ItemTask<Body> task(n, body);
        run(task);
    }

    /** A shared serial instance, for objects used without threads. */
    static const Parallel& serial();

    /** One loop's work for every member of the team. */
    struct Task {
        virtual ~Task() = default;
        virtual void execute(int thread) = 0;
    };
    /**
     * Runs task.execute(t) for every member t and returns when all are done (exceptions reach the caller). Inside
     * another task, or without workers, the members' shares run one after the other on the calling thread.
     */
    void run(Task& task) const;

    /**
     * Starts task.execute(0) on member 1 of the team and returns at once, so that the calling thread can do other work
     * meanwhile (the CPU kernel overlaps the fluid step with OpenMM's forces). The loops the task starts run on that
     * member alone until the caller reaches finishBackground(), which takes chunks of them as member 0; until then,
     * the loops the caller starts run serially on the caller. The chunks are the usual ones either way, so the
     * results are the same. Without workers the task runs here and now.
     */
    void startBackground(Task& task) const;
    /** Helps with the task of startBackground until it is done (none: returns at once) and rethrows what it threw. */
    void finishBackground() const;

private:
    template <class Body>
    struct RangeTask : Task {
        RangeTask(std::size_t n, std::size_t chunks, const Body& body) : n(n), chunks(chunks), next(0), body(body) {}
        void execute(int thread) override {
            for (std::size_t c = next++; c < chunks; c = next++) {
                const std::size_t begin = n * c / chunks, end = n * (c + 1) / chunks;
                if (begin < end)
                    body(begin, end, thread);
            }
        }
        std::size_t n, chunks;
        std::atomic<std::size_t> next;
        const Body& body;
    };
    template <class Body>
    struct ItemTask : Task {
        ItemTask(std::size_t n, const Body& body) : n(n), next(0), body(body) {}
        void execute(int thread) override {
            for (std::size_t i = next++; i < n; i = next++)
                body(i, thread);
        }
        std::size_t n;
        std::atomic<std::size_t> next;
        const Body& body;
    };
    struct Team;

    int numThreads_;
    std::unique_ptr<Team> team_;
};

} // namespace SELM

#endif
