#pragma once
// The persistent threads one match's data-parallel loops run on.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace strata::scan_matching {

// Worker threads for the data-parallel loops of one match (the correlative search over
// rotations, the curvature's score evaluations, the field's stamping). Each loop is cut into one
// contiguous chunk per thread and every chunk writes only its own outputs, combined afterwards in
// chunk order: the results do not depend on the thread count. Unlike common/parallel.h's
// ParallelFor (threads started per call, for work items of milliseconds), the threads live as long
// as the pool: a match runs dozens of loops of tens of microseconds each.
class WorkerPool {
 public:
  explicit WorkerPool(int threads);  // threads <= 1: every loop runs on the calling thread
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;
  int threads() const { return static_cast<int>(workers_.size()) + 1; }
  // Runs body(chunk, begin, end) over [0, n) cut into min(threads, n) contiguous chunks, chunk 0
  // on the calling thread; returns when every chunk is done.
  void For(int n, const std::function<void(int chunk, int begin, int end)>& body);

 private:
  void Work(int index);
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_, done_;
  // Written under mutex_ before generation_ is advanced; read by the workers after they see it.
  const std::function<void(int, int, int)>* body_ = nullptr;
  int n_ = 0;
  int chunks_ = 0;
  std::atomic<int64_t> generation_{0};  // one per loop
  std::atomic<int> pending_{0};         // worker chunks of the current loop not yet done
  std::atomic<bool> stop_{false};
};

}  // namespace strata::scan_matching
