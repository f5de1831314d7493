#include "core/scan_matching/points.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_set>

namespace strata::scan_matching {

Points ScanToPoints(const std::vector<float>& ranges, const ScanGeometry& g, double max_range_m) {
  Points points;
  points.reserve(ranges.size());
  const double limit = std::min(g.range_max_m, max_range_m);
  for (size_t i = 0; i < ranges.size(); ++i) {
    const double r = ranges[i];
    if (!(r >= g.range_min_m) || !(r < limit)) continue;
    const double a = g.angle_min_rad + g.angle_increment_rad * static_cast<double>(i);
    points.push_back(g.base_from_laser * Eigen::Vector2d(r * std::cos(a), r * std::sin(a)));
  }
  return points;
}

Points VoxelFilter(const Points& points, double cell_m) {
  Points out;
  out.reserve(points.size());
  std::unordered_set<uint64_t> seen;
  seen.reserve(points.size() * 2);
  for (const Eigen::Vector2d& p : points) {
    const auto ix = static_cast<int64_t>(std::floor(p.x() / cell_m));
    const auto iy = static_cast<int64_t>(std::floor(p.y() / cell_m));
    const uint64_t key = (static_cast<uint64_t>(ix) << 32) ^ static_cast<uint32_t>(iy);
    if (seen.insert(key).second) out.push_back(p);
  }
  return out;
}

Points Transform(const Pose2& a_from_b, const Points& points_b) {
  Points out;
  out.reserve(points_b.size());
  for (const auto& p : points_b) out.push_back(a_from_b * p);
  return out;
}

}  // namespace strata::scan_matching
