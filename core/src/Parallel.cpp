#include "selm/Parallel.h"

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

void Parallel::run(OpenMM::ThreadPool::Task& task) const {
    pool_->execute(task);
    pool_->waitForThreads();
}

} // namespace SELM
