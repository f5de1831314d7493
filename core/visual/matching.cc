#include "core/visual/matching.h"

#include <limits>

#include "core/visual/popcnt_clones.h"

namespace strata::visual {

// Cloned for processors with and without the POPCNT instruction (chosen once at load time):
// without it std::popcount is a library call that dominated the matching time.
STRATA_POPCNT_CLONES std::vector<Match> MatchDescriptors(const std::vector<Descriptor>& query,
                                                         const std::vector<Descriptor>& train,
                                                         const MatchOptions& options) {
  std::vector<Match> matches;
  if (query.empty() || train.empty()) return matches;
  const int n_q = static_cast<int>(query.size());
  const int n_t = static_cast<int>(train.size());
  std::vector<int> best_t(n_q, -1), best_d(n_q, std::numeric_limits<int>::max()),
      second_d(n_q, std::numeric_limits<int>::max());
  std::vector<int> best_q_for_t(n_t, -1), best_d_for_t(n_t, std::numeric_limits<int>::max());
  for (int q = 0; q < n_q; ++q) {
    for (int t = 0; t < n_t; ++t) {
      const int d = Hamming(query[q], train[t]);
      if (d < best_d[q]) {
        second_d[q] = best_d[q];
        best_d[q] = d;
        best_t[q] = t;
      } else if (d < second_d[q]) {
        second_d[q] = d;
      }
      if (d < best_d_for_t[t]) {
        best_d_for_t[t] = d;
        best_q_for_t[t] = q;
      }
    }
  }
  for (int q = 0; q < n_q; ++q) {
    const int t = best_t[q];
    if (t < 0 || best_d[q] > options.max_distance) continue;
    if (options.ratio < 1.0 && second_d[q] != std::numeric_limits<int>::max() &&
        static_cast<double>(best_d[q]) >= options.ratio * static_cast<double>(second_d[q])) {
      continue;
    }
    if (options.cross_check && best_q_for_t[t] != q) continue;
    matches.push_back({q, t, best_d[q]});
  }
  return matches;
}

}  // namespace strata::visual
