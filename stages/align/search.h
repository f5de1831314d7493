#pragma once
// A submap matched on the earlier sessions' map: globally (whole field, every heading) or near a
// predicted pose, then refined by Ceres, scored, checked for degeneracy, its information taken
// from the fit's curvature (as strata-loopclose does for its loops).
#include <string>

#include "core/scan_matching/branch_and_bound.h"
#include "stages/align/align.h"
#include "stages/align/session.h"

namespace strata::align {

// `v` with `digits` decimals, for the candidates' reasons.
std::string Fixed(double v, int digits);

// Fills found, map_from_anchor, score, hit_ratio, degenerate, information, scored and, for the
// failures, reason. `predicted` null: the global search.
void MatchSubmap(const scan_matching::MultiResolutionField& map, const Submap& submap,
                 const Options& options, const Pose2* predicted, Candidate* candidate);

}  // namespace strata::align
