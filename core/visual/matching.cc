#include "core/visual/matching.h"

#include <algorithm>
#include <limits>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "core/visual/popcnt_clones.h"
#include "core/visual/word_scan.h"

namespace strata::visual {
namespace {

constexpr int kNone = std::numeric_limits<int>::max();

// What the matching keeps of the distance matrix: per query its nearest train descriptor (ties:
// the lower index), that distance and the second smallest distance; per train descriptor its
// nearest query (ties: the lower index).
struct Nearest {
  std::vector<int> best_t, best_d, second_d, best_q_for_t;
  Nearest(size_t n_q, size_t n_t)
      : best_t(n_q, -1), best_d(n_q, kNone), second_d(n_q, kNone), best_q_for_t(n_t, -1) {}
};

// Cloned for processors with and without the POPCNT instruction (chosen once at load time):
// without it std::popcount is a library call that dominated the matching time.
STRATA_POPCNT_CLONES void NearestScalar(const std::vector<Descriptor>& query,
                                        const std::vector<Descriptor>& train, Nearest* out) {
  const int n_q = static_cast<int>(query.size());
  const int n_t = static_cast<int>(train.size());
  std::vector<int> best_d_for_t(n_t, kNone);
  for (int q = 0; q < n_q; ++q) {
    int& best_d = out->best_d[q];
    int& second_d = out->second_d[q];
    for (int t = 0; t < n_t; ++t) {
      const int d = Hamming(query[q], train[t]);
      if (d < best_d) {
        second_d = best_d;
        best_d = d;
        out->best_t[q] = t;
      } else if (d < second_d) {
        second_d = d;
      }
      if (d < best_d_for_t[t]) {
        best_d_for_t[t] = d;
        out->best_q_for_t[t] = q;
      }
    }
  }
}

#if defined(__x86_64__)
#define STRATA_VECTOR_MATCH 1
// The same minima, 8 train descriptors per AVX-512 VPOPCNTQ: the train set transposed in blocks
// of 8 (StoreInBlocks, as WordScan keeps its words); per query, each lane
// keeps its own best (distance, index) and second distance over the train descriptors it sees
// (indices increase within a lane, so a strict comparison keeps the lower one), and the lanes
// are merged at the end; per train descriptor, the running best query (queries in order).
// Integer distances throughout: the result is the scalar loop's, bit for bit.
__attribute__((target("avx512f,avx512vpopcntdq"))) void NearestAvx512(
    const std::vector<Descriptor>& query, const std::vector<Descriptor>& train, Nearest* out) {
  constexpr int kLanes = 8, kParts = kDescriptorBytes / 8;
  const size_t n_t = train.size();
  const size_t n_blocks = (n_t + kLanes - 1) / kLanes;
  std::vector<uint64_t> blocks;
  blocks.reserve(n_blocks * kLanes * kParts);
  for (size_t t = 0; t < n_t; ++t) StoreInBlocks(train[t], t, &blocks);
  // Lanes past n_t see kFar, farther than any real distance, and never win a comparison.
  constexpr int64_t kFar = 1 << 20;
  const __mmask8 last_valid =
      n_t % kLanes == 0 ? 0xff : static_cast<__mmask8>((1u << (n_t % kLanes)) - 1);
  // Per train lane: the best distance over the queries so far, and that query.
  std::vector<int64_t> col_d(n_blocks * kLanes, kFar), col_q(n_blocks * kLanes, -1);
  const __m512i far = _mm512_set1_epi64(kFar);
  const __m512i lane_index = _mm512_set_epi64(7, 6, 5, 4, 3, 2, 1, 0);
  alignas(64) int64_t lane_best[kLanes], lane_index_best[kLanes], lane_second[kLanes];
  for (size_t q = 0; q < query.size(); ++q) {
    uint64_t parts[kParts];
    std::memcpy(parts, query[q].data(), kDescriptorBytes);
    const __m512i q0 = _mm512_set1_epi64(parts[0]), q1 = _mm512_set1_epi64(parts[1]),
                  q2 = _mm512_set1_epi64(parts[2]), q3 = _mm512_set1_epi64(parts[3]);
    const __m512i qv = _mm512_set1_epi64(static_cast<int64_t>(q));
    __m512i best = far, second = far;
    __m512i best_i = _mm512_set1_epi64(-1);
    for (size_t b = 0; b < n_blocks; ++b) {
      const uint64_t* blk = blocks.data() + b * kLanes * kParts;
      __m512i d = _mm512_add_epi64(
          _mm512_add_epi64(
              _mm512_popcnt_epi64(_mm512_xor_si512(_mm512_loadu_si512(blk), q0)),
              _mm512_popcnt_epi64(_mm512_xor_si512(_mm512_loadu_si512(blk + kLanes), q1))),
          _mm512_add_epi64(
              _mm512_popcnt_epi64(_mm512_xor_si512(_mm512_loadu_si512(blk + 2 * kLanes), q2)),
              _mm512_popcnt_epi64(_mm512_xor_si512(_mm512_loadu_si512(blk + 3 * kLanes), q3))));
      if (b + 1 == n_blocks) d = _mm512_mask_mov_epi64(far, last_valid, d);
      const __mmask8 lower = _mm512_cmplt_epi64_mask(d, best);
      const __mmask8 below_second = _mm512_cmplt_epi64_mask(d, second);
      second = _mm512_mask_mov_epi64(_mm512_mask_mov_epi64(second, below_second, d), lower, best);
      best = _mm512_mask_mov_epi64(best, lower, d);
      best_i = _mm512_mask_mov_epi64(
          best_i, lower,
          _mm512_add_epi64(lane_index, _mm512_set1_epi64(static_cast<int64_t>(b * kLanes))));
      int64_t* cd = col_d.data() + b * kLanes;
      int64_t* cq = col_q.data() + b * kLanes;
      const __m512i c = _mm512_loadu_si512(cd);
      const __mmask8 col_lower = _mm512_cmplt_epi64_mask(d, c);
      if (col_lower) {
        _mm512_storeu_si512(cd, _mm512_mask_mov_epi64(c, col_lower, d));
        _mm512_storeu_si512(cq, _mm512_mask_mov_epi64(_mm512_loadu_si512(cq), col_lower, qv));
      }
    }
    _mm512_store_si512(lane_best, best);
    _mm512_store_si512(lane_index_best, best_i);
    _mm512_store_si512(lane_second, second);
    int winner = -1;
    for (int l = 0; l < kLanes; ++l) {
      if (lane_index_best[l] < 0) continue;
      if (winner < 0 || lane_best[l] < lane_best[winner] ||
          (lane_best[l] == lane_best[winner] && lane_index_best[l] < lane_index_best[winner])) {
        winner = l;
      }
    }
    if (winner < 0) continue;
    int64_t second_d = lane_second[winner];
    for (int l = 0; l < kLanes; ++l) {
      if (l != winner && lane_index_best[l] >= 0) second_d = std::min(second_d, lane_best[l]);
    }
    out->best_t[q] = static_cast<int>(lane_index_best[winner]);
    out->best_d[q] = static_cast<int>(lane_best[winner]);
    out->second_d[q] = second_d >= kFar ? kNone : static_cast<int>(second_d);
  }
  for (size_t t = 0; t < n_t; ++t) out->best_q_for_t[t] = static_cast<int>(col_q[t]);
}
#endif

}  // namespace

bool HasVectorMatching() {
#ifdef STRATA_VECTOR_MATCH
  return WordScan::HasVectorKernel();
#else
  return false;
#endif
}

std::vector<Match> MatchDescriptors(const std::vector<Descriptor>& query,
                                    const std::vector<Descriptor>& train,
                                    const MatchOptions& options, MatchKernel kernel) {
  std::vector<Match> matches;
  if (query.empty() || train.empty()) return matches;
  Nearest n(query.size(), train.size());
#ifdef STRATA_VECTOR_MATCH
  if (kernel == MatchKernel::kAuto && HasVectorMatching()) {
    NearestAvx512(query, train, &n);
  } else {
    NearestScalar(query, train, &n);
  }
#else
  NearestScalar(query, train, &n);
#endif
  for (int q = 0; q < static_cast<int>(query.size()); ++q) {
    const int t = n.best_t[q];
    if (t < 0 || n.best_d[q] > options.max_distance) continue;
    if (options.ratio < 1.0 && n.second_d[q] != kNone &&
        static_cast<double>(n.best_d[q]) >= options.ratio * static_cast<double>(n.second_d[q])) {
      continue;
    }
    if (options.cross_check && n.best_q_for_t[t] != q) continue;
    matches.push_back({q, t, n.best_d[q]});
  }
  return matches;
}

}  // namespace strata::visual
