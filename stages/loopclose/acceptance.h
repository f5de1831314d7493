#pragma once
// The laser loop closer's acceptance: score and hit ratio thresholds, then a strong score or a
// consistent partner (another candidate nearby in the sequence whose cycle through both loops and
// the front end closes); degenerate (corridor) loops as LaserOptions::degenerate says. Accepted
// loops become switchable loop edges anchor -> query.
#include <vector>

#include "formats/posegraph/posegraph.h"
#include "stages/loopclose/loopclose.h"
#include "stages/loopclose/submaps.h"

namespace strata::loopclose {

// The switchable loop edge anchor -> query of an accepted candidate.
posegraph::Edge LoopEdge(const Candidate& candidate);

// Sets consistent_partners, accepted and reason of every matched candidate, appends the loop
// edges to `graph`; returns the number accepted.
int AcceptLoops(const Keyframes& keyframes, const LaserOptions& options,
                std::vector<Candidate>* candidates, posegraph::Graph* graph);

}  // namespace strata::loopclose
