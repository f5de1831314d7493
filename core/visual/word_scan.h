#pragma once
// The vocabulary's nearest-word search: an exact scan over every word, fast.
//
// Why a scan and not an index: a word joins a descriptor within 40 bits (of 256) and the
// ratio test needs the second nearest word up to 44 bits, i.e. a radius of 17 % of the code.
// The exact sub-linear structure for Hamming radius search is multi-index hashing (Norouzi,
// Punjani, Fleet, CVPR 2012: 16 substrings of 16 bits, pigeonhole, buckets probed with up to 2
// flipped bits); on the simulated ward's real ORB words it is slower than the plain scan: ORB's
// bits are biased and correlated, so the buckets are far from uniform, and each descriptor pays
// about two thousand cache-missing bucket probes and reads several percent of the vocabulary as
// bucket candidates (bench/results.vocab.txt).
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

// The block layout of WordScan's words (and of MatchDescriptors' train set on AVX-512): block b
// holds codes 8b .. 8b+7, part p (bytes 8p .. 8p+7) of lane l at [32 b + 8 p + l]; lanes past
// the last code are zero. Stores code number `index`, growing `blocks` by a block when needed.
void StoreInBlocks(const Descriptor& code, size_t index, std::vector<uint64_t>* blocks);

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
  // The words in StoreInBlocks' layout; the lanes past size_ are never offered.
  std::vector<uint64_t> blocks_;
};

// A vocabulary tree over the word centres (Nister & Stewenius, CVPR 2006; DBoW2's and fbow's
// tree for binary words, Galvez-Lopez & Tardos 2012): hierarchical k-medians in Hamming space
// (k-means++ seeding, bitwise-majority centres), searched best-bin-first as FLANN's
// hierarchical clustering index does (Muja & Lowe 2012): the greedy descent to the nearest
// leaf, then the leaves behind the closest unexplored branches, until `checks` words have been
// compared. Approximate: it finds the nearest word most of the time, not always.
//
// Why written here: DBoW2, DBoW3 and fbow (the trees ORB-SLAM and RTAB-Map can use) are not
// packaged in Debian, and they train offline on a fixed vocabulary; FLANN's hierarchical
// clustering index (libflann, cv::flann) adds points but seeds its clustering with the global
// rand(), so its results depend on whatever else called rand(), and cv::flann cannot be asked
// for the two nearest within a radius in one call with our tie order. This one is incremental
// (words appended to the leaf their greedy descent reaches, a full leaf split by k-medians) and
// rebuilt from scratch by the owner when the number of words has doubled, so the cost of
// building stays O(log W) amortised per word; every random choice comes from SplitMix64 seeded
// by `seed` and the node, so the tree depends only on the words, in order.
struct WordTreeOptions {
  int branching = 16;   // children of an inner node (k of the k-medians)
  int leaf_words = 64;  // words of a leaf at build; a leaf splits past twice that
  int checks = 1024;    // words compared per search, at least (the first leaf in full)
  uint64_t seed = 1;
};

class WordTree {
 public:
  using Options = WordTreeOptions;
  explicit WordTree(Options options = {});
  // Rebuilds the tree over words[0 .. words.size()).
  void Build(const std::vector<Descriptor>& words);
  // Adds word `id` (the next one after those indexed) with centre `code`.
  void Insert(const Descriptor& code, int id);
  // near[i] = the two nearest words within `radius` bits of queries[i] among those the search
  // compares (NearestTwo's tie order), i < n. Safe for concurrent calls while nothing is added.
  void Search(const Descriptor* queries, size_t n, int radius, NearestTwo* near) const;
  // An order of queries[0 .. n) in which consecutive ones descend the tree alike (sorted by the
  // nodes of their greedy descent's first `levels` steps, stable): searched in that order they
  // read the same leaves while those are still in the cache. Each search is independent of the
  // others, so the order changes no result.
  std::vector<uint32_t> LocalityOrder(const Descriptor* queries, size_t n, int levels = 3) const;
  size_t size() const { return size_; }              // words indexed
  size_t built_size() const { return built_size_; }  // words at the last Build
  size_t node_count() const { return nodes_.size(); }

 private:
  struct Node {
    Descriptor centre{};
    int radius = 0;        // no word of the subtree is farther from the centre (the root: none)
    int first_child = -1;  // children first_child .. first_child + children - 1
    int children = 0;
    bool splittable = true;         // false: the k-medians could not divide its words
    std::vector<int> ids;           // leaf: its words
    std::vector<Descriptor> codes;  // and their centres (read in sequence by the search)
  };
  // Turns leaf `node` into an inner node over its words, recursively down to leaf_words.
  void Split(int node);
  Options options_;
  std::vector<Node> nodes_;  // [0] is the root
  size_t size_ = 0, built_size_ = 0;
};

}  // namespace strata::visual
