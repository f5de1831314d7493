#pragma once
// A pool of threads over an index range, for the stages whose work items are independent (their
// outputs are joined in index order afterwards, so results do not depend on the thread count).
#include <cstddef>
#include <functional>

namespace strata {

// Runs job(i) for i in [0, n) on `threads` threads (the caller's included); the first exception
// is rethrown after every thread has stopped. `on_main(done)`, when given, is called on the
// caller's thread after each of its jobs with the number of jobs finished so far (progress).
void ParallelFor(size_t n, int threads, const std::function<void(size_t)>& job,
                 const std::function<void(size_t)>& on_main = {});

}  // namespace strata
