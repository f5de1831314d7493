#include "core/visual/word_scan.h"

#include <algorithm>
#include <bit>
#include <cstring>
#include <functional>
#include <utility>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "core/visual/popcnt_clones.h"
#include "core/visual/rigid.h"

namespace strata::visual {
namespace {

constexpr int kLanes = 8;                     // words per block
constexpr int kParts = kDescriptorBytes / 8;  // 64-bit parts of a code
constexpr size_t kBlockWords = kLanes * kParts;
constexpr int kGroup = 4;            // queries compared with a block at once
constexpr size_t kTileBlocks = 256;  // blocks per tile (64 KiB: stays in L2 while read again)
static_assert(kParts == 4, "256-bit descriptors");

void LoadParts(const Descriptor& d, uint64_t* parts) { std::memcpy(parts, d.data(), 32); }

STRATA_POPCNT_CLONES void ScanScalar(const uint64_t* blocks, size_t size, const Descriptor* q,
                                     size_t n, int radius, NearestTwo* near) {
  const size_t n_blocks = (size + kLanes - 1) / kLanes;
  for (size_t tile = 0; tile < n_blocks; tile += kTileBlocks) {
    const size_t tile_end = std::min(n_blocks, tile + kTileBlocks);
    for (size_t i = 0; i < n; i += kGroup) {
      const int m = static_cast<int>(std::min<size_t>(kGroup, n - i));
      uint64_t qp[kGroup][kParts];
      for (int j = 0; j < m; ++j) LoadParts(q[i + j], qp[j]);
      for (size_t b = tile; b < tile_end; ++b) {
        const uint64_t* blk = blocks + b * kBlockWords;
        const int lanes = static_cast<int>(std::min<size_t>(kLanes, size - b * kLanes));
        for (int l = 0; l < lanes; ++l) {
          const uint64_t w0 = blk[l], w1 = blk[kLanes + l], w2 = blk[2 * kLanes + l],
                         w3 = blk[3 * kLanes + l];
          for (int j = 0; j < m; ++j) {
            const int d = std::popcount(w0 ^ qp[j][0]) + std::popcount(w1 ^ qp[j][1]) +
                          std::popcount(w2 ^ qp[j][2]) + std::popcount(w3 ^ qp[j][3]);
            if (d <= radius) near[i + j].Offer(static_cast<int>(b * kLanes + l), d);
          }
        }
      }
    }
  }
}

#if defined(__x86_64__)
#define STRATA_VECTOR_SCAN 1
// 8 words' distances per VPOPCNTQ: part p of the 8 words of a block XOR part p of the query,
// counted and summed over the four parts.
__attribute__((target("avx512f,avx512vpopcntdq"))) void ScanAvx512(const uint64_t* blocks,
                                                                   size_t size, const Descriptor* q,
                                                                   size_t n, int radius,
                                                                   NearestTwo* near) {
  const size_t n_blocks = (size + kLanes - 1) / kLanes;
  const __m512i r = _mm512_set1_epi64(radius);
  alignas(64) uint64_t d[kLanes];
  for (size_t tile = 0; tile < n_blocks; tile += kTileBlocks) {
    const size_t tile_end = std::min(n_blocks, tile + kTileBlocks);
    for (size_t i = 0; i < n; i += kGroup) {
      const int m = static_cast<int>(std::min<size_t>(kGroup, n - i));
      __m512i qp[kGroup][kParts];
      for (int j = 0; j < kGroup; ++j) {
        uint64_t parts[kParts];
        LoadParts(q[i + std::min(j, m - 1)], parts);
        for (int p = 0; p < kParts; ++p) qp[j][p] = _mm512_set1_epi64(parts[p]);
      }
      for (size_t b = tile; b < tile_end; ++b) {
        const uint64_t* blk = blocks + b * kBlockWords;
        const size_t lanes = std::min<size_t>(kLanes, size - b * kLanes);
        const __mmask8 valid = lanes == kLanes ? 0xff : static_cast<__mmask8>((1u << lanes) - 1);
        const __m512i w0 = _mm512_loadu_si512(blk), w1 = _mm512_loadu_si512(blk + kLanes),
                      w2 = _mm512_loadu_si512(blk + 2 * kLanes),
                      w3 = _mm512_loadu_si512(blk + 3 * kLanes);
        for (int j = 0; j < m; ++j) {
          const __m512i x = _mm512_add_epi64(
              _mm512_add_epi64(_mm512_popcnt_epi64(_mm512_xor_si512(w0, qp[j][0])),
                               _mm512_popcnt_epi64(_mm512_xor_si512(w1, qp[j][1]))),
              _mm512_add_epi64(_mm512_popcnt_epi64(_mm512_xor_si512(w2, qp[j][2])),
                               _mm512_popcnt_epi64(_mm512_xor_si512(w3, qp[j][3]))));
          __mmask8 k = _mm512_mask_cmple_epu64_mask(valid, x, r);
          if (!k) continue;
          _mm512_store_si512(d, x);
          for (; k; k &= static_cast<__mmask8>(k - 1)) {
            const int l = std::countr_zero(static_cast<unsigned>(k));
            near[i + j].Offer(static_cast<int>(b * kLanes + l), static_cast<int>(d[l]));
          }
        }
      }
    }
  }
}
#endif

}  // namespace

STRATA_POPCNT_CLONES void OfferLinear(const Descriptor& query, const std::vector<Descriptor>& words,
                                      int from, int radius, NearestTwo* near) {
  for (int w = from; w < static_cast<int>(words.size()); ++w) {
    const int d = Hamming(query, words[w]);
    if (d <= radius) near->Offer(w, d);
  }
}

void StoreInBlocks(const Descriptor& code, size_t index, std::vector<uint64_t>* blocks) {
  const size_t block = index / kLanes;
  if (blocks->size() < (block + 1) * kBlockWords) blocks->resize((block + 1) * kBlockWords, 0);
  uint64_t parts[kParts];
  LoadParts(code, parts);
  uint64_t* blk = blocks->data() + block * kBlockWords;
  for (int p = 0; p < kParts; ++p) blk[p * kLanes + index % kLanes] = parts[p];
}

void WordScan::Add(const Descriptor& code) {
  StoreInBlocks(code, size_, &blocks_);
  ++size_;
}

bool WordScan::HasVectorKernel() {
#ifdef STRATA_VECTOR_SCAN
  static const bool has =
      __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vpopcntdq");
  return has;
#else
  return false;
#endif
}

void WordScan::Search(const Descriptor* queries, size_t n, int radius, NearestTwo* near,
                      Kernel kernel) const {
  for (size_t i = 0; i < n; ++i) near[i] = NearestTwo();
  if (radius < 0 || size_ == 0 || n == 0) return;
#ifdef STRATA_VECTOR_SCAN
  if (kernel == Kernel::kAuto && HasVectorKernel()) {
    ScanAvx512(blocks_.data(), size_, queries, n, radius, near);
    return;
  }
#endif
  ScanScalar(blocks_.data(), size_, queries, n, radius, near);
}

// ---- WordTree ---------------------------------------------------------------------------------

namespace {

constexpr size_t kSample = 32;  // words per cluster the centres are fitted on, at most

// Nearest of `centres` to `code` (ties: the lower index).
STRATA_POPCNT_CLONES int NearestCentre(const Descriptor& code,
                                       const std::vector<Descriptor>& centres, int* distance) {
  int best = 0, best_d = Hamming(code, centres[0]);
  for (int c = 1; c < static_cast<int>(centres.size()); ++c) {
    const int d = Hamming(code, centres[c]);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  if (distance) *distance = best_d;
  return best;
}

// Bitwise majority of `members` (a bit is 1 when more than half have it): the Hamming median.
Descriptor Majority(const std::vector<const Descriptor*>& members) {
  int counts[kDescriptorBytes * 8] = {};
  for (const Descriptor* m : members) {
    for (int byte = 0; byte < kDescriptorBytes; ++byte) {
      const uint8_t v = (*m)[byte];
      for (int bit = 0; bit < 8; ++bit) counts[byte * 8 + bit] += (v >> bit) & 1;
    }
  }
  Descriptor out{};
  for (int byte = 0; byte < kDescriptorBytes; ++byte) {
    for (int bit = 0; bit < 8; ++bit) {
      if (2 * counts[byte * 8 + bit] > static_cast<int>(members.size())) out[byte] |= 1u << bit;
    }
  }
  return out;
}

// k-medians centres of `codes` (k-means++ seeding, then assignment and bitwise-majority updates),
// fitted on an evenly spaced sample of at most k * kSample of them.
std::vector<Descriptor> KMedians(const std::vector<Descriptor>& codes, int k, SplitMix64& rng) {
  std::vector<const Descriptor*> sample;
  const size_t want = std::min(codes.size(), static_cast<size_t>(k) * kSample);
  for (size_t i = 0; i < want; ++i) sample.push_back(&codes[i * codes.size() / want]);
  std::vector<Descriptor> centres = {*sample[rng.Below(sample.size())]};
  std::vector<int> nearest(sample.size());
  for (size_t i = 0; i < sample.size(); ++i) nearest[i] = Hamming(*sample[i], centres[0]);
  while (static_cast<int>(centres.size()) < k) {
    uint64_t total = 0;
    for (int d : nearest) total += static_cast<uint64_t>(d) * d;
    if (total == 0) break;  // every sample word is a centre already
    uint64_t pick = rng.Below(total);
    size_t chosen = 0;
    for (; chosen < sample.size(); ++chosen) {
      const uint64_t w = static_cast<uint64_t>(nearest[chosen]) * nearest[chosen];
      if (pick < w) break;
      pick -= w;
    }
    centres.push_back(*sample[chosen]);
    for (size_t i = 0; i < sample.size(); ++i) {
      nearest[i] = std::min(nearest[i], Hamming(*sample[i], centres.back()));
    }
  }
  constexpr int kIterations = 4;
  std::vector<int> assigned(sample.size(), -1);
  for (int it = 0; it < kIterations; ++it) {
    bool changed = false;
    for (size_t i = 0; i < sample.size(); ++i) {
      const int c = NearestCentre(*sample[i], centres, nullptr);
      changed |= c != assigned[i];
      assigned[i] = c;
    }
    if (!changed) break;
    std::vector<std::vector<const Descriptor*>> members(centres.size());
    for (size_t i = 0; i < sample.size(); ++i) members[assigned[i]].push_back(sample[i]);
    for (size_t c = 0; c < centres.size(); ++c) {
      if (!members[c].empty()) centres[c] = Majority(members[c]);
    }
  }
  return centres;
}

}  // namespace

WordTree::WordTree(Options options) : options_(options) {
  options_.branching = std::max(2, options_.branching);
  options_.leaf_words = std::max(1, options_.leaf_words);
  nodes_.emplace_back();
}

void WordTree::Split(int node) {
  const int k = options_.branching;
  const int limit = options_.leaf_words;
  // Depth first, with an explicit stack (degenerate data could nest deeply).
  std::vector<int> stack = {node};
  while (!stack.empty()) {
    const int n = stack.back();
    stack.pop_back();
    if (static_cast<int>(nodes_[n].ids.size()) <= limit || !nodes_[n].splittable) continue;
    SplitMix64 rng(options_.seed ^ (0x9e3779b97f4a7c15ULL * (static_cast<uint64_t>(n) + 1)));
    const std::vector<Descriptor> centres = KMedians(nodes_[n].codes, k, rng);
    std::vector<std::vector<int>> groups(centres.size());
    for (size_t i = 0; i < nodes_[n].codes.size(); ++i) {
      groups[NearestCentre(nodes_[n].codes[i], centres, nullptr)].push_back(static_cast<int>(i));
    }
    int used = 0;
    for (const auto& g : groups) used += !g.empty();
    if (used < 2) {  // identical words: nothing to divide
      nodes_[n].splittable = false;
      continue;
    }
    const int first = static_cast<int>(nodes_.size());
    nodes_.resize(nodes_.size() + used);
    Node& parent = nodes_[n];
    int child = first;
    for (size_t c = 0; c < centres.size(); ++c) {
      if (groups[c].empty()) continue;
      Node& ch = nodes_[child++];
      ch.centre = centres[c];
      for (int i : groups[c]) {
        ch.ids.push_back(parent.ids[i]);
        ch.codes.push_back(parent.codes[i]);
        ch.radius = std::max(ch.radius, Hamming(ch.centre, parent.codes[i]));
      }
    }
    parent.first_child = first;
    parent.children = used;
    parent.ids = {};
    parent.codes = {};
    for (int c = first + used - 1; c >= first; --c) stack.push_back(c);
  }
}

void WordTree::Build(const std::vector<Descriptor>& words) {
  nodes_.assign(1, Node());
  Node& root = nodes_[0];
  for (size_t w = 0; w < words.size(); ++w) {
    root.ids.push_back(static_cast<int>(w));
    root.codes.push_back(words[w]);
  }
  size_ = built_size_ = words.size();
  Split(0);
}

STRATA_POPCNT_CLONES void WordTree::Insert(const Descriptor& code, int id) {
  int n = 0;
  while (nodes_[n].children > 0) {
    const Node& node = nodes_[n];
    int best = node.first_child, best_d = Hamming(code, nodes_[best].centre);
    for (int c = node.first_child + 1; c < node.first_child + node.children; ++c) {
      const int d = Hamming(code, nodes_[c].centre);
      if (d < best_d) {
        best_d = d;
        best = c;
      }
    }
    n = best;
    nodes_[n].radius = std::max(nodes_[n].radius, best_d);
  }
  nodes_[n].ids.push_back(id);
  nodes_[n].codes.push_back(code);
  ++size_;
  if (static_cast<int>(nodes_[n].ids.size()) > 2 * options_.leaf_words) Split(n);
}

STRATA_POPCNT_CLONES std::vector<uint32_t> WordTree::LocalityOrder(const Descriptor* queries,
                                                                   size_t n, int levels) const {
  std::vector<std::pair<uint64_t, uint32_t>> keys(n);
  for (size_t i = 0; i < n; ++i) {
    uint64_t key = 0;
    int node = 0;
    for (int level = 0; level < levels; ++level) {
      int best = 0;  // the child index (0 when past a leaf)
      const Node& inner = nodes_[node];
      if (inner.children > 0) {
        int best_d = Hamming(queries[i], nodes_[inner.first_child].centre);
        for (int c = 1; c < inner.children; ++c) {
          const int d = Hamming(queries[i], nodes_[inner.first_child + c].centre);
          if (d < best_d) {
            best_d = d;
            best = c;
          }
        }
        node = inner.first_child + best;
      }
      key = (key << 16) | static_cast<uint64_t>(best);
    }
    keys[i] = {key, static_cast<uint32_t>(i)};
  }
  std::sort(keys.begin(), keys.end());
  std::vector<uint32_t> order(n);
  for (size_t i = 0; i < n; ++i) order[i] = keys[i].second;
  return order;
}

STRATA_POPCNT_CLONES void WordTree::Search(const Descriptor* queries, size_t n, int radius,
                                           NearestTwo* near) const {
  // Branches not taken: (distance of the query to their centre, node), the smallest first. A
  // branch whose words are all farther than needed (the triangle inequality: distance to the
  // centre minus the branch's radius) is dropped: past the search radius, or past the second
  // nearest word found so far (ties kept: a word at that distance with a lower index still
  // counts). Only the `checks` budget makes the search approximate.
  std::vector<std::pair<int, int>> heap;
  const auto later = std::greater<std::pair<int, int>>();
  for (size_t i = 0; i < n; ++i) {
    NearestTwo& found = near[i];
    found = NearestTwo();
    if (radius < 0 || size_ == 0) continue;
    const Descriptor& q = queries[i];
    auto limit = [&] { return found.second >= 0 ? found.second_distance : radius; };
    heap.clear();
    heap.emplace_back(0, 0);
    int checked = 0;
    while (!heap.empty() && checked < options_.checks) {
      std::pop_heap(heap.begin(), heap.end(), later);
      int node = heap.back().second;
      const int node_d = heap.back().first;
      heap.pop_back();
      if (node != 0 && node_d - nodes_[node].radius > limit()) continue;
      bool pruned = false;
      while (nodes_[node].children > 0) {  // greedy descent, the other children queued
        const Node& inner = nodes_[node];
        int best = -1, best_d = 0;
        for (int c = inner.first_child; c < inner.first_child + inner.children; ++c) {
          const int d = Hamming(q, nodes_[c].centre);
          if (d - nodes_[c].radius > limit()) continue;
          if (best < 0 || d < best_d) {
            if (best >= 0) {
              heap.emplace_back(best_d, best);
              std::push_heap(heap.begin(), heap.end(), later);
            }
            best = c;
            best_d = d;
          } else {
            heap.emplace_back(d, c);
            std::push_heap(heap.begin(), heap.end(), later);
          }
        }
        if (best < 0) {
          pruned = true;
          break;
        }
        node = best;
      }
      if (pruned) continue;
      const Node& leaf = nodes_[node];
      for (size_t w = 0; w < leaf.codes.size(); ++w) {
        const int d = Hamming(q, leaf.codes[w]);
        if (d <= radius) found.Offer(leaf.ids[w], d);
      }
      checked += static_cast<int>(leaf.codes.size());
    }
  }
}

}  // namespace strata::visual
