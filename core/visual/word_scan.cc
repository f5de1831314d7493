#include "core/visual/word_scan.h"

#include <algorithm>
#include <bit>
#include <cstring>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "core/visual/popcnt_clones.h"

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

void WordScan::Add(const Descriptor& code) {
  if (size_ % kLanes == 0) blocks_.resize(blocks_.size() + kBlockWords, 0);
  uint64_t parts[kParts];
  LoadParts(code, parts);
  uint64_t* blk = blocks_.data() + (size_ / kLanes) * kBlockWords;
  for (int p = 0; p < kParts; ++p) blk[p * kLanes + size_ % kLanes] = parts[p];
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

}  // namespace strata::visual
