#pragma once
// The global search of a submap over a whole map, as Cartographer's global constraint search
// (FastCorrelativeScanMatcher2D::MatchFullSubmap): no initial guess, every position of the map's
// field and every heading, by the multi-resolution branch and bound of branch_and_bound.h.
#include "core/scan_matching/branch_and_bound.h"
#include "core/scan_matching/points.h"

namespace strata::scan_matching {

// The best pose map_from_base of `points_base` anywhere on `map` (its field's whole rectangle,
// headings over the full turn) scoring at least `min_score`; `angular_step_rad` 0: one cell at
// the farthest point. Exact on that discretisation, as BranchAndBoundMatch.
MatchResult GlobalMatch(const MultiResolutionField& map, const Points& points_base,
                        double min_score, double angular_step_rad,
                        BranchAndBoundStats* stats = nullptr);

}  // namespace strata::scan_matching
