#include "common/parallel.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace strata {

void ParallelFor(size_t n, int threads, const std::function<void(size_t)>& job,
                 const std::function<void(size_t)>& on_main) {
  std::atomic<size_t> next{0}, done{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&](bool main) {
    while (true) {
      const size_t i = next.fetch_add(1);
      if (i >= n) break;
      {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (error) break;
      }
      try {
        job(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        break;
      }
      const size_t d = done.fetch_add(1) + 1;
      if (main && on_main) on_main(d);
    }
  };
  std::vector<std::thread> pool;
  const int extra = static_cast<int>(std::min<size_t>(n, threads > 1 ? threads : 1)) - 1;
  for (int t = 0; t < extra; ++t) pool.emplace_back(worker, false);
  worker(true);
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace strata
