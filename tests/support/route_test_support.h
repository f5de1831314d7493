#pragma once
// Helpers shared by the route tests: the exact footprint clearance of a path on an occupancy
// grid, and a labelled ASCII PCD writer (labels as formats/cloud: cloud::kLabelObstacle,
// cloud::kLabelGround).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <vector>

#include <Eigen/Core>

#include "common/file_io.h"
#include "formats/cloud/cloud.h"
#include "formats/grid/grid.h"
#include "types/pose2.h"

namespace strata::route::test {

// Smallest distance from the path (sampled every 1 cm) to any occupied cell's square of `g`.
inline double Clearance(const grid::OccupancyGrid& g, const std::vector<Pose2>& poses) {
  double best = 1e9;
  const double res = g.resolution_m;
  const int window = static_cast<int>(std::ceil(0.6 / res));
  for (size_t i = 1; i < poses.size(); ++i) {
    const Eigen::Vector2d a = poses[i - 1].translation(), b = poses[i].translation();
    const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / 0.01)));
    for (int k = 0; k <= n; ++k) {
      const Eigen::Vector2d q = a + (b - a) * (double(k) / n);
      const int cx = static_cast<int>(std::floor((q.x() - g.origin_m.x()) / res));
      const int cy = static_cast<int>(std::floor((q.y() - g.origin_m.y()) / res));
      for (int y = std::max(0, cy - window); y <= std::min(g.height - 1, cy + window); ++y) {
        for (int x = std::max(0, cx - window); x <= std::min(g.width - 1, cx + window); ++x) {
          if (g.at(x, y) < 65) continue;
          const double x0 = g.origin_m.x() + x * res, y0 = g.origin_m.y() + y * res;
          const double dx = std::max({x0 - q.x(), 0.0, q.x() - (x0 + res)});
          const double dy = std::max({y0 - q.y(), 0.0, q.y() - (y0 + res)});
          best = std::min(best, std::hypot(dx, dy));
        }
      }
    }
  }
  return best;
}

inline void WritePcd(const std::filesystem::path& path,
                     const std::vector<Eigen::Vector3f>& obstacles,
                     const std::vector<Eigen::Vector3f>& ground) {
  std::ostringstream s;
  const size_t n = obstacles.size() + ground.size();
  s << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z rgb label\n"
       "SIZE 4 4 4 4 4\nTYPE F F F U U\nCOUNT 1 1 1 1 1\nWIDTH "
    << n << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << n << "\nDATA ascii\n";
  for (const auto& p : obstacles)
    s << p.x() << " " << p.y() << " " << p.z() << " 0 " << cloud::kLabelObstacle << "\n";
  for (const auto& p : ground)
    s << p.x() << " " << p.y() << " " << p.z() << " 0 " << cloud::kLabelGround << "\n";
  WriteFileAtomic(path, s.str());
}

}  // namespace strata::route::test
