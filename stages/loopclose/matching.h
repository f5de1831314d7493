#pragma once
// The laser loop closer's matching: each candidate's query scan against its submap's stack by
// branch and bound over the drift window, then the Ceres refinement, its information and the
// degeneracy check; candidates in parallel, each result depending on its own inputs only.
#include <cstddef>
#include <vector>

#include "stages/loopclose/loopclose.h"
#include "stages/loopclose/submaps.h"

namespace strata::loopclose {

// Fills found, measured, score, hit_ratio, degenerate, weak_axis, information, scored and (for
// the failures) reason of every candidate; `query_index` as FindCandidates gives it.
void MatchCandidates(const Keyframes& keyframes, const std::vector<Submap>& submaps,
                     const std::vector<size_t>& query_index, const LaserOptions& options,
                     std::vector<Candidate>* candidates);

}  // namespace strata::loopclose
