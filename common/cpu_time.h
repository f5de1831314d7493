#pragma once
// CPU seconds of the whole process (every thread), the figure that holds on a loaded machine:
// what the benchmarks and the stages' per-part timings report beside wall time.
#include <time.h>

namespace strata {

inline double ProcessCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

}  // namespace strata
