#include "core/visual/vocabulary.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/error.h"
#include "common/parallel.h"
#include "core/visual/popcnt_clones.h"

namespace strata::visual {

namespace {

// The largest search radius that matters: a descriptor joins its nearest word when that word
// is within radius_bits and distance < ratio * second distance. A second word at s bits can
// only fail that test when ratio * s <= radius_bits; beyond the returned radius every second
// word passes it, and words farther than it change nothing.
int SearchRadius(const VocabularyOptions& o) {
  constexpr int kBits = kDescriptorBytes * 8;
  if (!(o.ratio > 0)) return kBits;  // every second word counts: search them all
  int s = -1;
  for (int d = 0; d <= kBits; ++d) {
    if (o.ratio * d <= o.radius_bits) s = d;
  }
  return std::clamp(std::max(o.radius_bits, s), -1, kBits);
}

}  // namespace

Vocabulary::Vocabulary(VocabularyOptions options)
    : options_(options), search_radius_(SearchRadius(options)) {}

std::vector<int> Vocabulary::Quantize(const std::vector<Descriptor>& descriptors, bool create,
                                      int threads) {
  if (threads < 1) throw Error("vocabulary: threads must be >= 1");
  const size_t n = descriptors.size();
  // 1. Against the words that exist now, independently for each descriptor.
  // In chunks of 64 descriptors, handed out one at a time to the workers.
  constexpr size_t kChunk = 64;
  std::vector<NearestTwo> near(n);
  if (tree_) {
    // The tree is searched in an order that keeps its leaves in the cache from one descriptor
    // to the next (LocalityOrder; the searches are independent, so the results are the same).
    const std::vector<uint32_t> order = tree_->LocalityOrder(descriptors.data(), n);
    std::vector<Descriptor> sorted(n);
    for (size_t i = 0; i < n; ++i) sorted[i] = descriptors[order[i]];
    std::vector<NearestTwo> found(n);
    ParallelFor((n + kChunk - 1) / kChunk, threads, [&](size_t c) {
      const size_t begin = c * kChunk;
      tree_->Search(sorted.data() + begin, std::min(kChunk, n - begin), search_radius_,
                    found.data() + begin);
    });
    for (size_t i = 0; i < n; ++i) near[order[i]] = found[i];
  } else {
    ParallelFor((n + kChunk - 1) / kChunk, threads, [&](size_t c) {
      const size_t begin = c * kChunk;
      scan_.Search(descriptors.data() + begin, std::min(kChunk, n - begin), search_radius_,
                   near.data() + begin);
    });
  }
  // 2. In input order: the words this call has made so far, then the decision.
  const int first_new = static_cast<int>(centres_.size());
  std::vector<int> words;
  words.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    NearestTwo& c = near[i];
    OfferLinear(descriptors[i], centres_, first_new, search_radius_, &c);
    // No second word within the search radius: any second word passes the ratio test.
    const bool distinct =
        c.second < 0 || static_cast<double>(c.best_distance) < options_.ratio * c.second_distance;
    if (c.best >= 0 && c.best_distance <= options_.radius_bits && distinct) {
      words.push_back(c.best);
    } else if (create) {
      centres_.push_back(descriptors[i]);
      scan_.Add(descriptors[i]);
      inverted_.emplace_back();
      words.push_back(static_cast<int>(centres_.size()) - 1);
    } else {
      words.push_back(-1);
    }
  }
  UpdateTree(first_new);
  return words;
}

void Vocabulary::UpdateTree(size_t first_new) {
  const size_t w = centres_.size();
  if (static_cast<int64_t>(w) < options_.tree_min_words || w == 0) return;
  if (!tree_ || w >= 2 * tree_->built_size()) {
    WordTree::Options o;
    o.branching = options_.tree_branching;
    o.leaf_words = options_.tree_leaf_words;
    o.checks = options_.tree_checks;
    tree_ = std::make_unique<WordTree>(o);
    tree_->Build(centres_);
    return;
  }
  // The words made since the last call, appended to the tree one at a time (in order).
  for (size_t i = first_new; i < w; ++i) tree_->Insert(centres_[i], static_cast<int>(i));
}

// Cloned with and without POPCNT, as MatchDescriptors (core/visual/matching.cc).
STRATA_POPCNT_CLONES std::vector<int> Vocabulary::QuantizeLinear(
    const std::vector<Descriptor>& descriptors, bool create) {
  const size_t first_new = centres_.size();
  std::vector<int> words;
  words.reserve(descriptors.size());
  for (const Descriptor& d : descriptors) {
    int best = -1, best_d = std::numeric_limits<int>::max(),
        second_d = std::numeric_limits<int>::max();
    for (int w = 0; w < static_cast<int>(centres_.size()); ++w) {
      const int dist = Hamming(d, centres_[w]);
      if (dist < best_d) {
        second_d = best_d;
        best_d = dist;
        best = w;
      } else if (dist < second_d) {
        second_d = dist;
      }
    }
    const bool distinct = second_d == std::numeric_limits<int>::max() ||
                          static_cast<double>(best_d) < options_.ratio * second_d;
    if (best >= 0 && best_d <= options_.radius_bits && distinct) {
      words.push_back(best);
    } else if (create) {
      centres_.push_back(d);
      scan_.Add(d);
      inverted_.emplace_back();
      words.push_back(static_cast<int>(centres_.size()) - 1);
    } else {
      words.push_back(-1);
    }
  }
  UpdateTree(first_new);
  return words;
}

void Vocabulary::AddImage(int id, const std::vector<int>& words) {
  const size_t at = std::lower_bound(ids_.begin(), ids_.end(), id) - ids_.begin();
  if (at < ids_.size() && ids_[at] == id) {
    throw Error("vocabulary: image " + std::to_string(id) + " added twice");
  }
  std::map<int, int> counts;
  int total = 0;
  for (int w : words) {
    if (w < 0) continue;
    if (w >= static_cast<int>(centres_.size())) {
      throw Error("vocabulary: word " + std::to_string(w) + " does not exist");
    }
    ++counts[w];
    ++total;
  }
  for (const auto& [w, c] : counts) inverted_[w][id] = c;
  image_counts_[id] = std::move(counts);
  ids_.insert(ids_.begin() + at, id);
  sizes_.insert(sizes_.begin() + at, total);
}

size_t Vocabulary::Slot(int id) const {
  // Ids 0, 1, 2, ... added in order (the loop closer's keyframes) are their own slots.
  if (id >= 0 && static_cast<size_t>(id) < ids_.size() && ids_[id] == id) return id;
  return std::lower_bound(ids_.begin(), ids_.end(), id) - ids_.begin();
}

std::map<int, double> Vocabulary::Weights(const std::map<int, int>& counts, int total) const {
  std::map<int, double> weights;
  if (total == 0) return weights;
  const double n = static_cast<double>(ids_.size());
  double norm = 0.0;
  for (const auto& [w, c] : counts) {
    const double df = static_cast<double>(inverted_[w].size());
    if (df <= 0.0) continue;
    const double value = (static_cast<double>(c) / total) * std::log(n / df);
    if (value <= 0.0) continue;
    weights[w] = value;
    norm += value;
  }
  if (norm > 0.0) {
    for (auto& [w, v] : weights) v /= norm;
  }
  return weights;
}

std::vector<std::pair<int, double>> Vocabulary::Score(const std::vector<int>& words) const {
  std::map<int, int> counts;
  int total = 0;
  for (int w : words) {
    if (w < 0 || w >= static_cast<int>(centres_.size())) continue;
    ++counts[w];
    ++total;
  }
  const std::map<int, double> q = Weights(counts, total);
  std::vector<double> sums(ids_.size(), 0.0);
  // Image weights depend on the current N and N_w; compute them for images sharing a word.
  std::map<int, std::map<int, double>> image_weights;
  for (const auto& [w, qw] : q) {
    for (const auto& [id, c] : inverted_[w]) {
      auto it = image_weights.find(id);
      if (it == image_weights.end()) {
        it = image_weights.emplace(id, Weights(image_counts_.at(id), sizes_[Slot(id)])).first;
      }
      const auto jw = it->second.find(w);
      if (jw == it->second.end()) continue;
      sums[Slot(id)] += std::abs(qw) + std::abs(jw->second) - std::abs(qw - jw->second);
    }
  }
  std::vector<std::pair<int, double>> scores(ids_.size());
  for (size_t k = 0; k < ids_.size(); ++k) scores[k] = {ids_[k], 0.5 * sums[k]};
  return scores;
}

std::vector<std::pair<int, double>> Vocabulary::TfIdfLikelihood(
    const std::vector<int>& words) const {
  std::vector<double> sums(ids_.size(), 0.0);
  std::vector<int> distinct;
  for (int w : words) {
    if (w >= 0 && w < static_cast<int>(centres_.size())) distinct.push_back(w);
  }
  std::sort(distinct.begin(), distinct.end());
  distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
  const double n = static_cast<double>(ids_.size()) + 1.0;  // the query is a place too
  for (int w : distinct) {
    const double n_w = static_cast<double>(inverted_[w].size()) + 1.0;
    const double idf = std::log10(n / n_w);
    if (idf == 0.0) continue;
    for (const auto& [id, c] : inverted_[w]) {
      const size_t k = Slot(id);
      const int n_j = sizes_[k];
      if (n_j > 0) sums[k] += static_cast<double>(c) * idf / n_j;
    }
  }
  std::vector<std::pair<int, double>> scores(ids_.size());
  for (size_t k = 0; k < ids_.size(); ++k) scores[k] = {ids_[k], sums[k]};
  return scores;
}

}  // namespace strata::visual
