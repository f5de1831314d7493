#pragma once
// The multi-resolution branch-and-bound correlative search (Hess et al. 2016, section V.C, as
// Cartographer's FastCorrelativeScanMatcher2D) for loop closures over large windows.
#include <cstdint>
#include <vector>

#include "core/scan_matching/correlative_search.h"
#include "core/scan_matching/likelihood_field.h"
#include "core/scan_matching/points.h"
#include "types/pose2.h"

namespace strata::scan_matching {

// The precomputed multi-resolution stack of a field for branch and bound: level h holds, at
// each cell, the maximum of level 0 over the 2^h x 2^h block whose lower-left cell it is.
class MultiResolutionField {
 public:
  MultiResolutionField(const LikelihoodField& field, int depth);
  const LikelihoodField& base() const { return base_; }
  int depth() const { return static_cast<int>(levels_.size()); }
  // Value of level h at cell (x, y); cells outside are 0.
  float at(int level, int x, int y) const;
  // Level h as a padded row-major array: cell (x, y) at (y + pad) * padded_width + x + pad, for
  // 0 <= x + pad < padded_width and 0 <= y + pad < padded_height (0 elsewhere, as at()).
  const float* level_data(int level) const { return levels_[level].data(); }
  int pad() const { return pad_; }
  int padded_width() const { return padded_width_; }
  int padded_height() const { return padded_height_; }

 private:
  LikelihoodField base_;
  int pad_;  // low-side padding of every level, 2^(depth-1) - 1 cells
  int padded_width_ = 0;
  int padded_height_ = 0;
  std::vector<std::vector<float>> levels_;
};

struct BranchAndBoundStats {
  int64_t scored_candidates = 0;  // candidates whose bound or score was computed
};

// Finds the pose in the window with the best score >= min_score, exactly as an exhaustive
// search on the same discretisation would (bounds from the precomputed stack prune the rest).
MatchResult BranchAndBoundMatch(const MultiResolutionField& field, const Points& points_base,
                                const Pose2& center, const SearchWindow& window, double min_score,
                                BranchAndBoundStats* stats = nullptr);

}  // namespace strata::scan_matching
