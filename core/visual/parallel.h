#pragma once
// A parallel loop for the visual stages: items handed out one at a time to `threads` workers
// (the calling thread is one of them). Each item writes only its own result, so what the loop
// computes does not depend on the thread count or on which worker ran an item.
#include <cstddef>
#include <functional>

namespace strata::visual {

// Runs job(item, worker) for every item in [0, n), worker in [0, min(threads, n)). The first
// exception thrown by a job is rethrown here once every worker has stopped; the items not yet
// started are then skipped.
void ParallelFor(size_t n, int threads, const std::function<void(size_t item, int worker)>& job);

}  // namespace strata::visual
