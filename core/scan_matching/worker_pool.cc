#include "core/scan_matching/worker_pool.h"

#include <algorithm>
#include <chrono>

namespace strata::scan_matching {

namespace {

// A loop of one match takes tens of microseconds and a match runs several (the fit evaluates
// its residuals a few dozen times): a thread woken through the kernel takes about as long to
// start. So the threads first poll the shared counters for about kSpinNs (yielding the core
// to other processes between polls), then sleep on the condition variables.
constexpr int64_t kSpinNs = 100000;

template <typename Ready>
bool SpinUntil(const Ready& ready) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::nanoseconds(kSpinNs);
  for (int i = 0;; ++i) {
    if (ready()) return true;
    if ((i & 63) == 63) {
      if (std::chrono::steady_clock::now() > until) return false;
      std::this_thread::yield();
    }
  }
}

}  // namespace

WorkerPool::WorkerPool(int threads) {
  for (int t = 1; t < threads; ++t) workers_.emplace_back([this, t] { Work(t); });
}

WorkerPool::~WorkerPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_.store(true);
  }
  start_.notify_all();
  for (std::thread& w : workers_) w.join();
}

void WorkerPool::For(int n, const std::function<void(int, int, int)>& body) {
  if (n <= 0) return;
  const int chunks = std::min(n, threads());
  if (chunks == 1) {
    body(0, 0, n);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    body_ = &body;
    n_ = n;
    chunks_ = chunks;
    pending_.store(threads() - 1);  // every worker reports, with a chunk or without
    generation_.fetch_add(1);       // publishes the fields above to the polling workers
  }
  start_.notify_all();
  body(0, 0, n / chunks);
  if (!SpinUntil([this] { return pending_.load() == 0; })) {
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [this] { return pending_.load() == 0; });
  }
}

void WorkerPool::Work(int index) {
  int64_t seen = 0;
  while (true) {
    auto ready = [&] { return stop_.load() || generation_.load() != seen; };
    if (!SpinUntil(ready)) {
      std::unique_lock<std::mutex> lock(mutex_);
      start_.wait(lock, ready);
    }
    if (stop_.load()) return;
    seen = generation_.load();
    const std::function<void(int, int, int)>* body = body_;
    const int n = n_, chunks = chunks_;
    if (index < chunks) {
      const int begin = static_cast<int>(int64_t{n} * index / chunks);
      const int end = static_cast<int>(int64_t{n} * (index + 1) / chunks);
      (*body)(index, begin, end);
    }
    if (pending_.fetch_sub(1) == 1) {
      std::lock_guard<std::mutex> lock(mutex_);  // the waiter checks under the lock
      done_.notify_one();
    }
  }
}

}  // namespace strata::scan_matching
