#include "stages/merge/loop_fusion.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>

#include "common/error.h"
#include "core/scan_matching/log_geometry.h"

namespace strata::merge {
namespace sm = scan_matching;

namespace {

std::string Figures(const char* fmt, double a, double b = 0, double c = 0, double d = 0) {
  char buffer[256];
  std::snprintf(buffer, sizeof buffer, fmt, a, b, c, d);
  return buffer;
}

Eigen::Isometry3d Lift(const Pose2& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(p.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  t.translation() = Eigen::Vector3d(p.x, p.y, 0.0);
  return t;
}

void SetCorrection(const Pose2& loop, const Pose2& other, CrossCheck* c) {
  const Pose2 d = Between(loop, other);
  c->correction_m = std::hypot(d.x, d.y);
  c->correction_rad = std::abs(NormalizeAngle(d.yaw));
}

bool Within(const CrossCheck& c, const LoopCheckOptions& o) {
  return c.correction_m <= o.agree_m && c.correction_rad <= o.agree_rad;
}

}  // namespace

const char* VerdictName(Verdict verdict) {
  switch (verdict) {
    case Verdict::kAgrees:
      return "agrees";
    case Verdict::kContradicts:
      return "contradicts";
    case Verdict::kNoEvidence:
      break;
  }
  return "no evidence";
}

LaserEvidence::LaserEvidence(const posegraph::Graph& laser_graph,
                             const log::LaserCalibration& calibration,
                             const std::vector<log::LaserScan>& scans,
                             const LoopCheckOptions& options)
    : options_(options) {
  std::vector<const posegraph::Node*> nodes;
  for (const posegraph::Node& n : laser_graph.nodes) nodes.push_back(&n);
  std::sort(nodes.begin(), nodes.end(), [](auto* a, auto* b) { return a->id < b->id; });
  const sm::ScanGeometry geometry = sm::ScanGeometryOf(calibration);
  base_from_laser_ = geometry.base_from_laser;
  for (const posegraph::Node* n : nodes) {
    if (n->id < 0 || n->id >= static_cast<int64_t>(scans.size())) {
      throw Error("laser node " + std::to_string(n->id) + " is not a scan index of the log");
    }
    travel_.push_back(poses_.empty() ? 0.0
                                     : travel_.back() + std::hypot(n->pose2.x - poses_.back().x,
                                                                   n->pose2.y - poses_.back().y));
    ids_.push_back(n->id);
    poses_.push_back(n->pose2);
    points_.push_back(sm::ScanToPoints(scans[n->id].ranges, geometry, options.laser_max_range_m));
  }
}

CrossCheck LaserEvidence::Check(int64_t a, int64_t b, const Pose2& a_from_b) const {
  CrossCheck c;
  const auto ia = std::lower_bound(ids_.begin(), ids_.end(), a) - ids_.begin();
  const auto ib = std::lower_bound(ids_.begin(), ids_.end(), b) - ids_.begin();
  if (ia >= static_cast<long>(ids_.size()) || ids_[ia] != a ||
      ib >= static_cast<long>(ids_.size()) || ids_[ib] != b) {
    c.detail = "no laser node";
    return c;
  }
  // The front end's drift window.
  const Pose2 drift = Between(Between(poses_[ia], poses_[ib]), a_from_b);
  c.drift_m = std::hypot(drift.x, drift.y);
  c.drift_rad = std::abs(NormalizeAngle(drift.yaw));
  c.travel_m = std::abs(travel_[ib] - travel_[ia]);
  c.window_m =
      std::min(options_.drift_max_m, options_.drift_base_m + options_.drift_per_m * c.travel_m);
  c.window_rad = std::min(options_.drift_max_rad,
                          options_.drift_base_rad + options_.drift_rad_per_m * c.travel_m);
  if (c.drift_m > c.window_m || c.drift_rad > c.window_rad) {
    c.verdict = Verdict::kContradicts;
    c.detail = Figures(
        "laser front end: the loop moves the newer node %.3f m %.3f rad from its front-end pose, "
        "beyond the drift window %.3f m %.3f rad",
        c.drift_m, c.drift_rad, c.window_m, c.window_rad);
    c.detail += Figures(" after %.1f m of travel", c.travel_m);
    return c;
  }
  // The scans around a in a's frame, without those around b (b is not matched to itself).
  const long k = options_.laser_map_nodes;
  std::vector<sm::Points> map;
  std::vector<Eigen::Vector2d> map_origins;  // the laser's position of each map scan
  size_t map_points = 0;
  for (long n = std::max(0L, ia - k); n <= std::min<long>(ids_.size() - 1, ia + k); ++n) {
    if (std::abs(n - ib) <= options_.laser_exclude_nodes) continue;
    const Pose2 a_from_n = Between(poses_[ia], poses_[n]);
    map.push_back(sm::Transform(a_from_n, points_[n]));
    map_origins.push_back((a_from_n * base_from_laser_).translation());
    map_points += map.back().size();
  }
  const sm::Points query = sm::VoxelFilter(points_[ib], options_.laser_voxel_m);
  if (map_points < 50 || query.size() < 20) {
    c.detail = "too few laser points (" + std::to_string(map_points) + " around the older node, " +
               std::to_string(query.size()) + " in the newer scan)";
    return c;
  }
  const sm::LikelihoodField field(map, options_.laser_resolution_m, options_.laser_sigma_m, 1.0,
                                  options_.laser_max_gap_m);
  // Free space: the cells the map's beams crossed, short of their last 0.15 m.
  std::vector<uint8_t> free(static_cast<size_t>(field.width()) * field.height(), 0);
  const double step = 0.5 * options_.laser_resolution_m;
  for (size_t m = 0; m < map.size(); ++m) {
    const Eigen::Vector2d origin = map_origins[m];
    for (const Eigen::Vector2d& p : map[m]) {
      const double length = (p - origin).norm() - 0.15;
      const Eigen::Vector2d dir = (p - origin).normalized();
      for (double d = 0; d < length; d += step) {
        const Eigen::Vector2d c = field.ToCell(origin + d * dir);
        const int x = static_cast<int>(std::lround(c.x())),
                  y = static_cast<int>(std::lround(c.y()));
        if (x >= 0 && y >= 0 && x < field.width() && y < field.height()) {
          free[static_cast<size_t>(y) * field.width() + x] = 1;
        }
      }
    }
  }
  // Share of b's points at `pose` that fall in free space, away from any surface.
  auto in_free_space = [&](const Pose2& pose) {
    int inside = 0;
    for (const Eigen::Vector2d& p : sm::Transform(pose, query)) {
      const Eigen::Vector2d c = field.ToCell(p);
      const int x = static_cast<int>(std::lround(c.x())), y = static_cast<int>(std::lround(c.y()));
      if (x < 0 || y < 0 || x >= field.width() || y >= field.height()) continue;
      inside += free[static_cast<size_t>(y) * field.width() + x] && field.at(x, y) < 0.5f;
    }
    return static_cast<double>(inside) / query.size();
  };
  const double hit_at_loop = sm::HitRatio(field, query, a_from_b);
  const sm::RefineResult fine = sm::Refine(field, query, a_from_b, a_from_b, {});
  const double hit_refined = sm::HitRatio(field, query, fine.pose);
  Pose2 fit = fine.pose;
  c.hit_ratio = hit_refined;
  if (hit_refined < hit_at_loop) {
    fit = a_from_b;
    c.hit_ratio = hit_at_loop;
  }
  SetCorrection(a_from_b, fit, &c);
  c.free_share = in_free_space(a_from_b);
  const bool fits = c.hit_ratio >= options_.agree_hit_ratio;
  if (fits && Within(c, options_)) {
    c.verdict = Verdict::kAgrees;
  } else if (fits || c.free_share >= options_.max_free_share) {
    c.verdict = Verdict::kContradicts;  // the laser fits elsewhere, or sees through the walls
  }
  c.detail =
      Figures("laser: hit ratio %.3f at the loop's pose, %.3f after refinement %.3f m %.3f rad",
              hit_at_loop, hit_refined, c.correction_m, c.correction_rad);
  c.detail += Figures("; %.3f of the points in the older scans' free space", c.free_share);
  return c;
}

CrossCheck CameraCheck(const features::Keyframe& i, const features::Keyframe& j,
                       const features::Intrinsics& intrinsics,
                       const Eigen::Isometry3d& base_from_camera, const Pose2& laser,
                       const strata::visual::PairOptions& visual, const LoopCheckOptions& options) {
  CrossCheck c;
  strata::visual::PairOptions loose =
      visual;  // a loop is no step between keyframes: no jump limits
  loose.max_translation_m = 1e9;
  loose.max_rotation_rad = 2 * std::numbers::pi;
  const strata::visual::PairResult p = strata::visual::MatchPair(i, j, loose);
  c.inliers = p.inliers;
  if (p.accepted) {
    const Eigen::Isometry3d base = base_from_camera * p.from_from_to * base_from_camera.inverse();
    const Eigen::Matrix3d r = base.rotation();
    const Pose2 v{base.translation().x(), base.translation().y(), std::atan2(r(1, 0), r(0, 0))};
    SetCorrection(laser, v, &c);
    c.verdict = Within(c, options) ? Verdict::kAgrees : Verdict::kContradicts;
    c.detail = Figures("camera: RANSAC %.0f inliers, %.3f m %.3f rad from the loop", p.inliers,
                       c.correction_m, c.correction_rad);
    return c;
  }
  // No match: would the camera have seen j's scene from i at the laser's pose?
  const Eigen::Isometry3d i_from_j = base_from_camera.inverse() * Lift(laser) * base_from_camera;
  int valid = 0, seen = 0;
  for (size_t k = 0; k < j.points.size(); ++k) {
    if (!j.valid[k]) continue;
    ++valid;
    const Eigen::Vector3d q = i_from_j * j.points[k].cast<double>();
    if (q.z() < 0.3) continue;
    const double u = intrinsics.fx * q.x() / q.z() + intrinsics.cx;
    const double v = intrinsics.fy * q.y() / q.z() + intrinsics.cy;
    if (u >= 0 && v >= 0 && u < intrinsics.width && v < intrinsics.height) ++seen;
  }
  c.view_overlap = valid > 0 ? static_cast<double>(seen) / valid : 0.0;
  const bool should_see = c.view_overlap >= options.min_view_overlap &&
                          std::abs(NormalizeAngle(laser.yaw)) <= options.max_view_yaw_rad;
  c.verdict = should_see ? Verdict::kContradicts : Verdict::kNoEvidence;
  c.detail = Figures(
      "camera: no match (%.0f inliers); %.2f of the newer keyframe's points in the "
      "older one's view at the loop's pose, views %.2f rad apart",
      p.inliers, c.view_overlap, std::abs(NormalizeAngle(laser.yaw)));
  return c;
}

}  // namespace strata::merge
