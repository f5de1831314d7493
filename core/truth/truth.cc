#include "core/truth/truth.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>

namespace strata::truth {

std::optional<Eigen::Isometry3d> PoseAt(const trajectory::Trajectory& trajectory, double stamp) {
  if (trajectory.empty() || !(stamp >= trajectory.front().stamp) ||
      !(stamp <= trajectory.back().stamp)) {
    return std::nullopt;
  }
  const auto it =
      std::lower_bound(trajectory.begin(), trajectory.end(), stamp,
                       [](const trajectory::StampedPose& p, double t) { return p.stamp < t; });
  if (it->stamp == stamp || it == trajectory.begin()) return it->pose;
  const trajectory::StampedPose& a = *(it - 1);
  const trajectory::StampedPose& b = *it;
  const double f = (stamp - a.stamp) / (b.stamp - a.stamp);
  const Eigen::Quaterniond qa(a.pose.linear()), qb(b.pose.linear());
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = qa.slerp(f, qb).toRotationMatrix();
  p.translation() = (1.0 - f) * a.pose.translation() + f * b.pose.translation();
  return p;
}

Pose2 PlanarPose(const Eigen::Isometry3d& pose) {
  const Eigen::Matrix3d& r = pose.linear();
  return {pose.translation().x(), pose.translation().y(), std::atan2(r(1, 0), r(0, 0))};
}

std::vector<Revisit> FindRevisits(const std::vector<Pose2>& poses, const RevisitOptions& o) {
  // Earlier poses by cell of max_distance_m: a pose's neighbours lie in the 3 x 3 cells around.
  const double cell = std::max(1e-3, o.max_distance_m);
  auto key = [&](int64_t x, int64_t y) {
    return (static_cast<uint64_t>(x) << 32) ^ (static_cast<uint64_t>(y) & 0xffffffffu);
  };
  std::unordered_map<uint64_t, std::vector<size_t>> cells;
  std::vector<double> s(poses.size(), 0.0);
  std::vector<Revisit> out;
  size_t inserted = 0;  // poses [0, inserted) are in the cells
  for (size_t k = 0; k < poses.size(); ++k) {
    if (k > 0) s[k] = s[k - 1] + (poses[k].translation() - poses[k - 1].translation()).norm();
    // Earlier poses become searchable once they are more than min_travel_m of travel back.
    while (inserted < k && s[k] - s[inserted] > o.min_travel_m) {
      const Pose2& p = poses[inserted];
      cells[key(static_cast<int64_t>(std::floor(p.x / cell)),
                static_cast<int64_t>(std::floor(p.y / cell)))]
          .push_back(inserted);
      ++inserted;
    }
    const int64_t cx = static_cast<int64_t>(std::floor(poses[k].x / cell));
    const int64_t cy = static_cast<int64_t>(std::floor(poses[k].y / cell));
    Revisit best;
    bool found = false;
    for (int64_t y = cy - 1; y <= cy + 1; ++y) {
      for (int64_t x = cx - 1; x <= cx + 1; ++x) {
        const auto it = cells.find(key(x, y));
        if (it == cells.end()) continue;
        for (size_t j : it->second) {
          const double d = (poses[k].translation() - poses[j].translation()).norm();
          const double yaw = std::abs(NormalizeAngle(poses[k].yaw - poses[j].yaw));
          if (d > o.max_distance_m || yaw > o.max_yaw_rad) continue;
          if (!found || d < best.distance_m || (d == best.distance_m && j < best.earlier)) {
            best = {k, j, d, yaw};
            found = true;
          }
        }
      }
    }
    if (found) out.push_back(best);
  }
  return out;
}

}  // namespace strata::truth
