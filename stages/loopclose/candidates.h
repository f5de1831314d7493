#pragma once
// The laser loop closer's candidates: for every `query_stride`-th keyframe, the earlier submaps
// within the drift radius of its current pose (found through a uniform grid over submap centres,
// never all pairs), the `max_candidates_per_query` best ranked.
#include <string>
#include <vector>

#include "stages/loopclose/loopclose.h"
#include "stages/loopclose/submaps.h"

namespace strata::loopclose {

// The candidates in query order; `query_index` receives each one's index into keyframes.nodes.
std::vector<Candidate> FindCandidates(const Keyframes& keyframes,
                                      const std::vector<Submap>& submaps,
                                      const LaserOptions& options,
                                      std::vector<size_t>* query_index);

// `v` with `digits` decimals: the numbers of the candidates' reasons.
std::string Fixed(double v, int digits = 3);

}  // namespace strata::loopclose
