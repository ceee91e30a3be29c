#include "selm/Parallel.h"
#include <atomic>
#include <openmm/internal/ThreadPool.h>

namespace SELM {

Parallel::Parallel(int numThreads) : numThreads_(numThreads > 1 ? numThreads : 1) {
    if (numThreads_ > 1)
        pool_ = std::make_unique<OpenMM::ThreadPool>(numThreads_);
}

Parallel::~Parallel() = default;

const Parallel& Parallel::serial() {
    static const Parallel instance(1);
    return instance;
}

void Parallel::forRange(std::size_t n, const std::function<void(std::size_t, std::size_t, int)>& body) const {
    if (!pool_ || n < 2) {
        body(0, n, 0);
        return;
    }
    const int threads = numThreads_;
    pool_->execute([&](OpenMM::ThreadPool&, int thread) {
        const std::size_t begin = n * thread / threads, end = n * (thread + 1) / threads;
        if (begin < end)
            body(begin, end, thread);
    });
    pool_->waitForThreads();
}

void Parallel::forEachItem(std::size_t n, const std::function<void(std::size_t, int)>& body) const {
    if (!pool_ || n < 2) {
        for (std::size_t i = 0; i < n; i++)
            body(i, 0);
        return;
    }
    std::atomic<std::size_t> next(0);
    pool_->execute([&](OpenMM::ThreadPool&, int thread) {
        for (std::size_t i = next++; i < n; i = next++)
            body(i, thread);
    });
    pool_->waitForThreads();
}

} // namespace SELM
