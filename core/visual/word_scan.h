#pragma once
// The vocabulary's nearest-word search: an exact scan over every word, fast.
//
// Why a scan and not an index: a word joins a descriptor within 40 bits (of 256) and the
// ratio test needs the second nearest word up to 44 bits, i.e. a radius of 17 % of the code.
// The exact sub-linear structure for Hamming radius search is multi-index hashing (Norouzi,
// Punjani, Fleet, CVPR 2012: 16 substrings of 16 bits, pigeonhole, buckets probed with up to 2
// flipped bits); it was written and measured first on the simulated ward's real ORB words
// (218 keyframes, 436k descriptors, 219k words): ~1800 bucket probes per descriptor, each a
// cache miss, and 8.4 % of the vocabulary read as bucket candidates (ORB's bits are biased and
// correlated, so the buckets are far from uniform): 118 CPU s against 70 s for the plain scan.
// The packaged alternatives are approximate (FLANN's LSH index in libflann and OpenCV, which
// RTAB-Map uses for binary words; DBoW2/3's offline k-means tree finds a near word, not the
// nearest) or this same scan (OpenCV's BFMatcher, FAISS's IndexBinaryFlat; FAISS's
// IndexBinaryMultiHash is multi-index hashing again). So the scan stays, made cheaper: the
// words are also kept transposed in blocks of 8 (each of the four 64-bit parts of 8 words
// side by side), and 4 descriptors are compared with a block at once: with AVX-512 VPOPCNTDQ
// that is 8 distances per instruction with each block read once per 4 descriptors; without, a
// scalar loop over the same blocks. Both are exact (integer distances); results never depend
// on which one ran.
#include <cstdint>
#include <vector>

#include "core/visual/matching.h"

namespace strata::visual {

// The nearest and second nearest words found within a radius; (distance, word) ordered
// lexicographically, so ties go to the lower word index. word -1: none within the radius.
struct NearestTwo {
  int best = -1, best_distance = 0;
  int second = -1, second_distance = 0;
  // Considers word `w` at distance `d` (each word offered once).
  void Offer(int w, int d) {
    if (best < 0 || d < best_distance || (d == best_distance && w < best)) {
      second = best;
      second_distance = best_distance;
      best = w;
      best_distance = d;
    } else if (second < 0 || d < second_distance || (d == second_distance && w < second)) {
      second = w;
      second_distance = d;
    }
  }
};

// Offers words[from .. end) within `radius` bits of `query` to `near` (a plain scan).
void OfferLinear(const Descriptor& query, const std::vector<Descriptor>& words, int from,
                 int radius, NearestTwo* near);

class WordScan {
 public:
  enum class Kernel { kAuto, kScalar };
  // Appends `code` as word size().
  void Add(const Descriptor& code);
  size_t size() const { return size_; }
  // near[i] = the two nearest words within `radius` bits of queries[i], for i < n. Safe for
  // concurrent calls while nothing is added. kScalar forces the portable loop (tests).
  void Search(const Descriptor* queries, size_t n, int radius, NearestTwo* near,
              Kernel kernel = Kernel::kAuto) const;
  // True when Search uses AVX-512 VPOPCNTDQ on this processor.
  static bool HasVectorKernel();

 private:
  size_t size_ = 0;
  // Block b holds words 8b .. 8b+7: part p (bytes 8p .. 8p+7) of lane l at [32 b + 8 p + l];
  // the lanes past size_ are zero and never offered.
  std::vector<uint64_t> blocks_;
};

}  // namespace strata::visual
