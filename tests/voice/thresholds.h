#pragma once
// The rule that picks the recogniser's two thresholds on the development set (README.md here).
#include <string>
#include <vector>

#include "stages/route/voice.h"

namespace strata::voice_test {

struct Item {
  double gap = 0.0;     // Recognition::gap()
  double margin = 0.0;  // Recognition::margin()
  bool good = false;    // names a marker and the best candidate is that marker
};

struct Thresholds {
  double max_gap_per_frame = 0.0;
  double min_margin_per_frame = 0.0;
  int accepted_good = 0;  // good items accepted with them
  int good = 0;           // good items in all
};

// Accepting means gap <= max_gap and margin >= min_margin. Every "bad" item (one naming no
// marker, or whose best candidate is another marker) must be refused. Among the pairs taken at
// the good items' own values that refuse every bad item and accept the most good ones, the most
// cautious (least max_gap, then greatest min_margin) is taken; then each threshold is loosened
// halfway towards the nearest bad item it keeps out (max_gap first), so neither sits on a sample.
// A gap or margin of ±route::kNotMeasured (no candidate, no second candidate, front ends that
// disagree) is kept out by any threshold and is not a sample to move halfway to: the margin
// then loosens to half its value, the gap stays.
Thresholds ChooseThresholds(const std::vector<Item>& items);

}  // namespace strata::voice_test
