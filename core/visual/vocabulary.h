#pragma once
// An incremental vocabulary of binary visual words with an inverted index and TF-IDF scoring,
// after RTAB-Map's incremental dictionary (Labbé & Michaud 2013) with DBoW2's L1 score
// (Gálvez-López & Tardós 2012). No offline training: words are created as images arrive.
//
// Quantisation: a descriptor joins its nearest word when the Hamming distance is at most
// `radius_bits` and, if there is a second nearest word, the nearest is clearly better
// (distance < ratio * second); otherwise it becomes a new word whose centre is that descriptor.
// Word centres never move, so the assignment of a stored image never changes afterwards.
// The nearest words come from an exact scan over every word (core/visual/word_scan.h: why not
// an exact index), up to the radius beyond which a second word can no longer fail the ratio
// test; ties go to the lower word index. That costs O(words) per descriptor, so O(N^2) over a
// log of N keyframes. From `tree_min_words` words on they come from the vocabulary tree
// (WordTree: O(log words) per descriptor, approximate: a descriptor that misses its nearest
// word may become a word of its own), built then and rebuilt each time the words have doubled;
// the words a call creates are still compared exactly with the later descriptors of that call.
// Threads: the descriptors of one call are compared with the words that existed before it in
// parallel; the words the call creates are then checked and made in input order, so the
// result does not depend on the thread count.
//
// Scoring: image j is the vector v_j[w] = tf * idf with tf = n_wj / n_j (occurrences of word w
// over the words of j) and idf = log(N / N_w) (N images, N_w of them contain w), normalised to
// unit L1 norm. s(q, j) = 1 - 0.5 * |v_q - v_j|_1, in [0, 1]; computed through the inverted index
// as 0.5 * sum_w (|q_w| + |j_w| - |q_w - j_w|) over shared words.
//
// RTAB-Map's likelihood (TfIdfLikelihood; its Memory::computeLikelihood with
// Kp/TfIdfLikelihoodUsed, the default): s(q, j) = sum over the distinct words w of q that j holds
// of (n_wj / n_j) * log10(N / N_w), N the stored images plus the query, N_w those holding w (the
// query among them). Unnormalised: only its mean and spread over the candidates matter.
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <utility>
#include <vector>

#include "core/visual/matching.h"
#include "core/visual/word_scan.h"

namespace strata::visual {

struct VocabularyOptions {
  int radius_bits = 40;  // a descriptor joins a word within this Hamming distance (of 256)
  double ratio = 0.9;    // and only when nearest < ratio * second nearest
  // Nearest-word search: the exact scan while the vocabulary holds fewer words than this, the
  // vocabulary tree (approximate, word_scan.h) from then on. The default never uses the tree.
  int64_t tree_min_words = INT64_MAX;
  int tree_branching = 16;   // WordTree::Options: children of an inner node
  int tree_leaf_words = 64;  // words of a leaf at build
  int tree_checks = 1024;    // words compared per descriptor, at least
};

class Vocabulary {
 public:
  explicit Vocabulary(VocabularyOptions options = {});

  // The word of each descriptor. With `create`, descriptors far from every word become new
  // words (in input order); without, they get -1. `threads` workers (>= 1) search the words;
  // the result is the same for any number.
  std::vector<int> Quantize(const std::vector<Descriptor>& descriptors, bool create,
                            int threads = 1);
  // The same by the plain scan, one descriptor and one word at a time, in order (the code the
  // blocked, threaded scan replaced): the reference the tests compare Quantize with.
  std::vector<int> QuantizeLinear(const std::vector<Descriptor>& descriptors, bool create);
  // Adds image `id` (ids unique, any order) with its words to the inverted index.
  void AddImage(int id, const std::vector<int>& words);
  // TF-IDF L1 scores of the query words against every stored image (ids increasing); images
  // sharing no word score 0. The query is not added.
  std::vector<std::pair<int, double>> Score(const std::vector<int>& words) const;
  // RTAB-Map's TF-IDF likelihood of the query words against every stored image (ids
  // increasing); images sharing no word score 0. The query is not added.
  std::vector<std::pair<int, double>> TfIdfLikelihood(const std::vector<int>& words) const;

  size_t word_count() const { return centres_.size(); }
  size_t image_count() const { return ids_.size(); }
  const Descriptor& centre(int word) const { return centres_[word]; }
  // Radius the words are searched to: radius_bits, or more when a second word that far could
  // still fail the ratio test.
  int search_radius() const { return search_radius_; }
  // True once the nearest words come from the tree.
  bool uses_tree() const { return tree_ != nullptr; }

 private:
  // L1-normalised TF-IDF vector of a bag of words (word -> weight).
  std::map<int, double> Weights(const std::map<int, int>& counts, int total) const;
  VocabularyOptions options_;
  int search_radius_ = 0;
  std::vector<Descriptor> centres_;
  WordScan scan_;  // centres_ again, transposed for the scan
  // The vocabulary tree over centres_, made when the words reach tree_min_words and rebuilt
  // whenever their number has doubled since (amortised O(log W) per word).
  std::unique_ptr<WordTree> tree_;
  void UpdateTree(size_t first_new);
  // word -> (image id -> occurrences)
  std::vector<std::map<int, int>> inverted_;
  // The image ids in increasing order and their numbers of words, side by side: the scores'
  // sums live in a plain array of that order (a map per query cost O(N log N)).
  std::vector<int> ids_, sizes_;
  size_t Slot(int id) const;
  std::map<int, std::map<int, int>> image_counts_;  // image id -> (word -> occurrences)
};

}  // namespace strata::visual
