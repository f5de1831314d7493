#include "core/scan_matching/global_search.h"

#include <algorithm>
#include <numbers>

namespace strata::scan_matching {

MatchResult GlobalMatch(const MultiResolutionField& map, const Points& points_base,
                        double min_score, double angular_step_rad, BranchAndBoundStats* stats) {
  const LikelihoodField& field = map.base();
  const double res = field.resolution_m();
  // The window centred on the field's middle cell, half as wide as its longer side (plus a
  // cell), puts the base origin on every cell; the yaw window is the full turn (headings -n..n
  // steps, n = floor(pi / step): none twice, none more than a step from a searched one).
  const Eigen::Vector2d middle =
      field.origin_m() + res * Eigen::Vector2d(0.5 * field.width(), 0.5 * field.height());
  const double half_m = 0.5 * res * std::max(field.width(), field.height()) + res;
  const double step = AngularStep(points_base, res, angular_step_rad);
  const int n = static_cast<int>(std::floor(std::numbers::pi / step));
  SearchWindow window;
  window.linear_m = half_m;
  window.angular_rad = (n - 0.25) * step;  // BranchAndBoundMatch takes ceil(angular / step) = n
  window.angular_step_rad = step;
  return BranchAndBoundMatch(map, points_base, {middle.x(), middle.y(), 0.0}, window, min_score,
                             stats);
}

}  // namespace strata::scan_matching
