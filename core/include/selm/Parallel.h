#ifndef SELM_PARALLEL_H_
#define SELM_PARALLEL_H_

#include <cstddef>
#include <functional>
#include <memory>

namespace OpenMM {
class ThreadPool;
}

namespace SELM {

/**
 * Loops of the numerics core over threads of an OpenMM::ThreadPool, or serially. Work is split into
 * contiguous ranges by thread; loops whose results must not depend on the thread count write disjoint
 * outputs (no reductions across threads).
 */
class Parallel {
public:
    explicit Parallel(int numThreads = 1);
    ~Parallel();
    Parallel(const Parallel&) = delete;
    Parallel& operator=(const Parallel&) = delete;

    int numThreads() const { return numThreads_; }
    /** body(begin, end, thread) for the contiguous share of [0, n) of each thread. */
    void forRange(std::size_t n, const std::function<void(std::size_t, std::size_t, int)>& body) const;
    /** body(item, thread) for items handed out one at a time (uneven work). */
    void forEachItem(std::size_t n, const std::function<void(std::size_t, int)>& body) const;

    /** A shared serial instance, for objects used without threads. */
    static const Parallel& serial();

private:
    int numThreads_;
    std::unique_ptr<OpenMM::ThreadPool> pool_;
};

} // namespace SELM

#endif
