#ifndef SELM_PARALLEL_H_
#define SELM_PARALLEL_H_

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <memory>
#include <utility>

namespace SELM {

/**
 * Loops of the numerics core over a team of threads, or serially. Work is split into fixed contiguous chunks
 * that the members take as they come free; loops whose results must not depend on the thread count write
 * disjoint outputs (no reductions across threads, or reductions over fixed blocks added in order). The loop
 * bodies are passed by reference (templates, no std::function), so a parallel loop allocates nothing.
 *
 * A step runs some 100 short parallel loops (several per conjugate-gradient iteration, each tens of
 * microseconds of work), so a loop's hand-off must cost next to nothing. The calling thread (member 0) publishes
 * the loop's chunk counter and takes chunks itself; the other members, spinning for the next loop, take chunks from
 * the same counter; the loop ends when every chunk is done. The caller waits only for chunks another member took:
 * a member that has lost its core, or is asleep, and took none delays no loop (it finds the counter spent when it
 * comes). Members waiting for the next loop spin for a short while and then sleep, so that between steps, while
 * OpenMM computes forces on its own threads, they take no core; the caller waiting for a chunk spins briefly and
 * then sleeps too.
 *
 * On a shared host a member can lose its core in the middle of a chunk, and the caller then waits for the
 * scheduler to give it back (milliseconds, against loops of microseconds). The team measures the share of the
 * time the caller spends in such waits, and when it is large it runs its loops on the caller alone for a while
 * (contended()), with the same chunks, so with the same results, then tries the team again.
 *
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
     * would wait on the slowest. The chunks do not depend on which thread takes them, nor on whether the team runs
     * the loop or the caller alone.
     */
    template <class Body>
    void forRange(std::size_t n, const Body& body) const {
        if (!team_ || n < 2) {
            body(std::size_t(0), n, 0);
            return;
        }
        const std::size_t chunks = std::min(n, (std::size_t) (ChunksPerThread * numThreads_));
        RangeLoop<Body> loop(n, chunks, body);
        runLoop(loop, chunks);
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
        ItemLoop<Body> loop(body);
        runLoop(loop, n);
    }

    class Member;
    /**
     * body(member) on every member of the team at once, each with its index (the caller is member 0; member t always
     * runs on the team's thread t, so a member finds the data it wrote in the last region in its own cache), passing
     * member.barrier() together: one hand-off for a whole pass of dependent loops, each member working on its own
     * share. Without workers, inside a loop, beside a background task, or while contended(), body runs once on the
     * caller as the only member: the body must then do every member's share (Member::count() is 1). Exceptions reach the
     * caller (a member that throws releases the others from their barriers).
     */
    template <class Body>
    void forMembers(const Body& body) const {
        if (!team_ || !regionsRunOnTeam()) {
            const Member solo(nullptr, 0, 1);
            body(solo);
            return;
        }
        RegionBody<Body> region(body);
        runRegion(region);
    }

    /** A shared serial instance, for objects used without threads. */
    static const Parallel& serial();

    /** Work for startBackground: execute(0) runs on member 1. */
    struct Task {
        virtual ~Task() = default;
        virtual void execute(int thread) = 0;
    };

    /**
     * Starts task.execute(0) on member 1 of the team and returns at once, so that the calling thread can do other work
     * meanwhile (the CPU kernel overlaps the fluid step with OpenMM's forces). The loops the task starts run on that
     * member alone until the caller reaches finishBackground(), which takes chunks of them as member 0; until then,
     * the loops the caller starts run serially on the caller. The chunks are the usual ones either way, so the
     * results are the same. Without workers, inside a loop, or while contended(), the task runs here and now.
     */
    void startBackground(Task& task) const;
    /** Helps with the task of startBackground until it is done (none: returns at once) and rethrows what it threw. */
    void finishBackground() const;

    /**
     * Whether the team runs its loops on the calling thread alone for now, because its members lost their cores
     * in the middle of chunks (another process competes for the cores) and the caller's waits for them took a
     * large share of its time. It tries the team again after a while, waiting longer each time the contention
     * persists. Read on the calling thread only (the state is the caller's): elsewhere (a loop's chunk, the
     * background task) false.
     */
    bool contended() const;
    /** Whether forMembers would run its region on the whole team now: not nested, not in the background task, not contended. */
    bool regionsRunOnTeamNow() const;

    /** One loop of the team: chunk(c, thread) for each chunk c, on whichever member takes it. */
    struct Loop {
        virtual void chunk(std::size_t c, int thread) = 0;

    protected:
        ~Loop() = default;
    };

    /** What a region's body is run with (forMembers). */
    class Member {
    public:
        Member(const Parallel* team, int index, int count) : team_(team), index_(index), count_(count) {}
        int index() const { return index_; }
        int count() const { return count_; }
        /** Returns when every member has reached it (a member's writes before it are seen by all after it). */
        void barrier() const {
            if (count_ > 1)
                team_->barrier(index_);
        }
        /** This member's contiguous share of [0, n): count() equal shares in index order, their bounds multiples of `align`. */
        std::pair<std::size_t, std::size_t> share(std::size_t n, std::size_t align = 1) const {
            const std::size_t blocks = (n + align - 1) / align;
            return {std::min(n, align * (blocks * index_ / count_)), std::min(n, align * (blocks * (index_ + 1) / count_))};
        }

    private:
        const Parallel* team_;
        int index_, count_;
    };

private:
    struct Region {
        virtual void run(const Member& member) = 0;

    protected:
        ~Region() = default;
    };
    template <class Body>
    struct RegionBody final : Region {
        explicit RegionBody(const Body& body) : body(body) {}
        void run(const Member& member) override { body(member); }
        const Body& body;
    };
    bool regionsRunOnTeam() const;
    void runRegion(Region& region) const;
    void barrier(int member) const;

    /** Runs loop.chunk(c, .) for c < chunks on the team, or serially (inside a loop, beside a background task, contended). */
    void runLoop(Loop& loop, std::size_t chunks) const;

    template <class Body>
    struct RangeLoop final : Loop {
        RangeLoop(std::size_t n, std::size_t chunks, const Body& body) : n(n), chunks(chunks), body(body) {}
        void chunk(std::size_t c, int thread) override {
            const std::size_t begin = n * c / chunks, end = n * (c + 1) / chunks;
            if (begin < end)
                body(begin, end, thread);
        }
        std::size_t n, chunks;
        const Body& body;
    };
    template <class Body>
    struct ItemLoop final : Loop {
        explicit ItemLoop(const Body& body) : body(body) {}
        void chunk(std::size_t i, int thread) override { body(i, thread); }
        const Body& body;
    };
    struct Team;

    int numThreads_;
    std::unique_ptr<Team> team_;
};

} // namespace SELM

#endif
