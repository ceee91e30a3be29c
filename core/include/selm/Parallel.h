#ifndef SELM_PARALLEL_H_
#define SELM_PARALLEL_H_

#include <atomic>
#include <cstddef>
#include <memory>
#include <openmm/internal/ThreadPool.h>

namespace SELM {

/**
 * Loops of the numerics core over threads of an OpenMM::ThreadPool, or serially. Work is split into
 * contiguous ranges by thread; loops whose results must not depend on the thread count write disjoint
 * outputs (no reductions across threads). The loop bodies are passed by reference (templates, no
 * std::function), so a parallel loop allocates nothing.
 */
class Parallel {
public:
    explicit Parallel(int numThreads = 1);
    ~Parallel();
    Parallel(const Parallel&) = delete;
    Parallel& operator=(const Parallel&) = delete;

    int numThreads() const { return numThreads_; }

    /** body(begin, end, thread) for the contiguous share of [0, n) of each thread. */
    template <class Body>
    void forRange(std::size_t n, const Body& body) const {
        if (!pool_ || n < 2) {
            body(std::size_t(0), n, 0);
            return;
        }
        RangeTask<Body> task(n, numThreads_, body);
        run(task);
    }

    /** body(item, thread) for items handed out one at a time (uneven work). */
    template <class Body>
    void forEachItem(std::size_t n, const Body& body) const {
        if (!pool_ || n < 2) {
            for (std::size_t i = 0; i < n; i++)
                body(i, 0);
            return;
        }
        ItemTask<Body> task(n, body);
        run(task);
    }

    /** A shared serial instance, for objects used without threads. */
    static const Parallel& serial();

private:
    template <class Body>
    struct RangeTask : OpenMM::ThreadPool::Task {
        RangeTask(std::size_t n, int threads, const Body& body) : n(n), threads(threads), body(body) {}
        void execute(OpenMM::ThreadPool&, int thread) override {
            const std::size_t begin = n * thread / threads, end = n * (thread + 1) / threads;
            if (begin < end)
                body(begin, end, thread);
        }
        std::size_t n;
        int threads;
        const Body& body;
    };
    template <class Body>
    struct ItemTask : OpenMM::ThreadPool::Task {
        ItemTask(std::size_t n, const Body& body) : n(n), next(0), body(body) {}
        void execute(OpenMM::ThreadPool&, int thread) override {
            for (std::size_t i = next++; i < n; i = next++)
                body(i, thread);
        }
        std::size_t n;
        std::atomic<std::size_t> next;
        const Body& body;
    };
    void run(OpenMM::ThreadPool::Task& task) const;

    int numThreads_;
    std::unique_ptr<OpenMM::ThreadPool> pool_;
};

} // namespace SELM

#endif
