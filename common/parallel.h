#pragma once
// The one way Strata runs threads. A WorkerPool keeps its threads for many short loops (the scan
// matcher runs several per scan); ParallelFor runs one loop on threads started for it. Every form
// keeps results independent of the thread count: items are handed out in index order, per-worker
// state is the caller's (indexed by worker), and ordered output is emitted in index order.
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

namespace strata {

class WorkerPool {
 public:
  explicit WorkerPool(int threads);  // threads <= 1: every loop runs on the calling thread
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;
  int threads() const { return static_cast<int>(workers_.size()) + 1; }

  // Runs body(chunk, begin, end) over [0, n) cut into min(threads, n) contiguous chunks, chunk 0
  // on the calling thread; returns when every chunk is done. The first exception of a chunk is
  // rethrown after all have finished.
  void For(int n, const std::function<void(int chunk, int begin, int end)>& body);

  // Runs job(worker, i) for i in [0, n), handed out one at a time in increasing i; `worker` in
  // [0, threads()) names the thread (index per-worker state by it; worker 0 is the caller).
  // `on_main(done)`, when given, is called on the caller's thread after each of its items with the
  // number finished so far (progress). After an exception no new item starts; the first one is
  // rethrown once every thread has stopped.
  void ForEach(size_t n, const std::function<void(int worker, size_t i)>& job,
               const std::function<void(size_t done)>& on_main = {});

  // ForEach whose items are then emitted in order: emit(i) is called for i = 0, 1, … as soon as
  // items 0..i are done, one call at a time (on whichever thread finished the last of them). A
  // worker starts item i only when i < emitted + window, so at most `window` finished items wait
  // for their predecessors (the caller's memory stays O(window), not O(n)).
  void ForEachOrdered(size_t n, size_t window, const std::function<void(int worker, size_t i)>& job,
                      const std::function<void(size_t i)>& emit);

 private:
  void Work(int index);
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_, done_;
  // Written under mutex_ before generation_ is advanced; read by the workers after they see it.
  const std::function<void(int, int, int)>* body_ = nullptr;
  int n_ = 0;
  int chunks_ = 0;
  std::exception_ptr error_;            // first exception of the current loop (under mutex_)
  std::atomic<int64_t> generation_{0};  // one per loop
  std::atomic<int> pending_{0};         // worker chunks of the current loop not yet done
  std::atomic<bool> stop_{false};
};

// Runs job(i) for i in [0, n) on `threads` threads (the caller's included); the first exception
// is rethrown after every thread has stopped. `on_main(done)`, when given, is called on the
// caller's thread after each of its jobs with the number of jobs finished so far (progress).
void ParallelFor(size_t n, int threads, const std::function<void(size_t)>& job,
                 const std::function<void(size_t)>& on_main = {});

// With per-worker state: job(worker, i), worker in [0, ParallelWorkers(n, threads)).
void ParallelFor(size_t n, int threads, const std::function<void(int worker, size_t i)>& job);
// The number of threads ParallelFor(n, threads, …) runs: min(n, max(threads, 1)), at least 1.
int ParallelWorkers(size_t n, int threads);

// With ordered output: make(worker, i) computes item i on some worker; emit(i, value) receives
// the values in increasing i, one call at a time, at most `window` finished values waiting.
template <typename T, typename Make, typename Emit>
void ParallelForOrdered(size_t n, int threads, size_t window, const Make& make, const Emit& emit) {
  std::mutex mutex;
  std::map<size_t, T> finished;  // done, waiting for their predecessors
  WorkerPool pool(ParallelWorkers(n, threads));
  pool.ForEachOrdered(
      n, window,
      [&](int worker, size_t i) {
        T value = make(worker, i);
        std::lock_guard<std::mutex> lock(mutex);
        finished.emplace(i, std::move(value));
      },
      [&](size_t i) {
        typename std::map<size_t, T>::node_type node;
        {
          std::lock_guard<std::mutex> lock(mutex);
          node = finished.extract(i);
        }
        emit(i, std::move(node.mapped()));
      });
}

}  // namespace strata
