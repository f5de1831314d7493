#include "tests/voice/thresholds.h"

#include <algorithm>
#include <limits>
#include <set>

namespace strata::voice_test {

Thresholds ChooseThresholds(const std::vector<Item>& items) {
  std::set<double> gaps, margins{0.0};
  for (const Item& i : items) {
    if (i.good) {
      gaps.insert(i.gap);
      margins.insert(i.margin);
    }
  }
  Thresholds best;
  best.accepted_good = -1;
  for (const Item& i : items) best.good += i.good;
  for (double g : gaps) {
    for (auto m = margins.rbegin(); m != margins.rend(); ++m) {
      int accepted = 0;
      bool safe = true;
      for (const Item& i : items) {
        if (i.gap <= g && i.margin >= *m) {
          if (!i.good) safe = false;
          accepted += i.good;
        }
      }
      // Least max_gap first (gaps ascending), then greatest min_margin (margins descending):
      // only a strictly better count replaces the pair found first.
      if (safe && accepted > best.accepted_good) {
        best.accepted_good = accepted;
        best.max_gap_per_frame = g;
        best.min_margin_per_frame = *m;
      }
    }
  }
  if (best.accepted_good <= 0) {
    best.accepted_good = 0;
    return best;
  }
  const double inf = std::numeric_limits<double>::infinity();
  double next_gap = inf;
  for (const Item& i : items) {
    if (!i.good && i.margin >= best.min_margin_per_frame && i.gap > best.max_gap_per_frame &&
        i.gap < route::kNotMeasured) {
      next_gap = std::min(next_gap, i.gap);
    }
  }
  if (next_gap < inf) best.max_gap_per_frame = 0.5 * (best.max_gap_per_frame + next_gap);
  double next_margin = -inf;
  for (const Item& i : items) {
    if (!i.good && i.gap <= best.max_gap_per_frame && i.margin < best.min_margin_per_frame &&
        i.margin > -route::kNotMeasured) {
      next_margin = std::max(next_margin, i.margin);
    }
  }
  best.min_margin_per_frame = next_margin > -inf ? 0.5 * (best.min_margin_per_frame + next_margin)
                                                 : 0.5 * best.min_margin_per_frame;
  best.accepted_good = 0;
  for (const Item& i : items) {
    best.accepted_good +=
        i.good && i.gap <= best.max_gap_per_frame && i.margin >= best.min_margin_per_frame;
  }
  return best;
}

}  // namespace strata::voice_test
