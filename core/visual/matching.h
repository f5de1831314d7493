#pragma once
// Binary descriptors (ORB, 256 bits) and their brute-force Hamming matching.
#include <bit>
#include <cstdint>
#include <cstring>
#include <vector>

#include "types/descriptor.h"

namespace strata::visual {

inline int Hamming(const Descriptor& a, const Descriptor& b) {
  int d = 0;
  for (int i = 0; i < kDescriptorBytes; i += 8) {
    uint64_t x, y;
    std::memcpy(&x, a.data() + i, 8);
    std::memcpy(&y, b.data() + i, 8);
    d += std::popcount(x ^ y);
  }
  return d;
}

struct Match {
  int query = 0;  // index into the query set
  int train = 0;  // index into the train set
  int distance = 0;
};

struct MatchOptions {
  int max_distance = 80;    // matches farther than this (bits of 256) are dropped
  double ratio = 0.9;       // Lowe's ratio: best < ratio * second best (1 disables)
  bool cross_check = true;  // keep only mutual nearest neighbours
};

// kScalar forces the portable loop (tests); kAuto takes AVX-512 VPOPCNTDQ where the processor
// has it. Both give the same matches (integer distances).
enum class MatchKernel { kAuto, kScalar };
bool HasVectorMatching();  // kAuto runs the AVX-512 kernel on this processor

// For each query descriptor, its nearest train descriptor, filtered as `options` says. The
// result is ordered by query index; ties are broken by the lower train index (deterministic).
std::vector<Match> MatchDescriptors(const std::vector<Descriptor>& query,
                                    const std::vector<Descriptor>& train,
                                    const MatchOptions& options,
                                    MatchKernel kernel = MatchKernel::kAuto);

}  // namespace strata::visual
