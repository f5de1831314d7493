#pragma once
// A submap matched on the earlier sessions' map: globally (whole field, every heading) or near a
// predicted pose, then refined by Ceres, scored, checked for degeneracy, its information taken
// from the fit's curvature (as strata-loopclose does for its loops).
#include <memory>
#include <string>

#include "core/scan_matching/branch_and_bound.h"
#include "stages/align/align.h"
#include "stages/align/session.h"

namespace strata::align {

// The earlier sessions' map: the coarse stack of the global search and the fine one.
struct MapStacks {
  std::unique_ptr<scan_matching::MultiResolutionField> coarse, fine;
};

// `v` with `digits` decimals, for the candidates' reasons.
std::string Fixed(double v, int digits);

// Fills found, map_from_anchor, score, hit_ratio, degenerate, information, scored and, for the
// failures, reason. `predicted` null: the global search.
void MatchSubmap(const MapStacks& map, const Submap& submap, const Options& options,
                 const Pose2* predicted, Candidate* candidate);

}  // namespace strata::align
