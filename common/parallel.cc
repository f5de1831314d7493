#include "common/parallel.h"

#include <algorithm>
#include <chrono>
#include <exception>

namespace strata {
namespace {

// A loop of one scan match takes tens of microseconds and a match runs several (the fit evaluates
// its residuals a few dozen times): a thread woken through the kernel takes about as long to
// start. So the threads first poll the shared counters for about kSpinNs (yielding the core to
// other processes between polls), then sleep on the condition variables.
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
    error_ = nullptr;
    pending_.store(threads() - 1);  // every worker reports, with a chunk or without
    generation_.fetch_add(1);       // publishes the fields above to the polling workers
  }
  start_.notify_all();
  std::exception_ptr error;
  try {
    body(0, 0, n / chunks);
  } catch (...) {
    error = std::current_exception();
  }
  if (!SpinUntil([this] { return pending_.load() == 0; })) {
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [this] { return pending_.load() == 0; });
  }
  if (!error) {
    std::lock_guard<std::mutex> lock(mutex_);
    error = error_;
  }
  if (error) std::rethrow_exception(error);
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
      try {
        (*body)(index, begin, end);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (!error_) error_ = std::current_exception();
      }
    }
    if (pending_.fetch_sub(1) == 1) {
      std::lock_guard<std::mutex> lock(mutex_);
      done_.notify_all();
    }
  }
}

void WorkerPool::ForEach(size_t n, const std::function<void(int, size_t)>& job,
                         const std::function<void(size_t)>& on_main) {
  if (n == 0) return;
  std::atomic<size_t> next{0}, done{0};
  std::atomic<bool> failed{false};
  const int workers = static_cast<int>(std::min<size_t>(n, static_cast<size_t>(threads())));
  For(workers, [&](int worker, int, int) {
    while (!failed.load()) {
      const size_t i = next.fetch_add(1);
      if (i >= n) return;
      try {
        job(worker, i);
      } catch (...) {
        failed.store(true);
        throw;
      }
      const size_t d = done.fetch_add(1) + 1;
      if (worker == 0 && on_main) on_main(d);
    }
  });
}

void WorkerPool::ForEachOrdered(size_t n, size_t window,
                                const std::function<void(int, size_t)>& job,
                                const std::function<void(size_t)>& emit) {
  if (n == 0) return;
  window = std::max<size_t>(window, 1);
  std::mutex mutex;
  std::condition_variable changed;
  size_t next = 0, emitted = 0;
  bool failed = false;
  std::vector<char> done(n, 0);
  const int workers = static_cast<int>(std::min<size_t>(n, static_cast<size_t>(threads())));
  For(workers, [&](int worker, int, int) {
    for (;;) {
      size_t i;
      {
        std::unique_lock<std::mutex> lock(mutex);
        if (failed || next >= n) return;
        i = next++;
        changed.wait(lock, [&] { return failed || i < emitted + window; });
        if (failed) return;
      }
      try {
        job(worker, i);
        std::lock_guard<std::mutex> lock(mutex);
        done[i] = 1;
        for (; emitted < n && done[emitted]; ++emitted) emit(emitted);
        changed.notify_all();
      } catch (...) {
        {
          std::lock_guard<std::mutex> lock(mutex);
          failed = true;
        }
        changed.notify_all();
        throw;
      }
    }
  });
}

int ParallelWorkers(size_t n, int threads) {
  return static_cast<int>(std::max<size_t>(1, std::min<size_t>(n, threads > 1 ? threads : 1)));
}

void ParallelFor(size_t n, int threads, const std::function<void(size_t)>& job,
                 const std::function<void(size_t)>& on_main) {
  WorkerPool pool(ParallelWorkers(n, threads));
  pool.ForEach(
      n, [&](int, size_t i) { job(i); }, on_main);
}

void ParallelFor(size_t n, int threads, const std::function<void(int, size_t)>& job) {
  WorkerPool pool(ParallelWorkers(n, threads));
  pool.ForEach(n, job);
}

}  // namespace strata
