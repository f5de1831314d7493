#include "tests/fullpipe/bundle_score.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include "formats/grid/grid.h"
#include "formats/markers/markers.h"
#include "formats/trajectory/tum.h"
#include "stages/eval/eval.h"
#include "stages/route/route.h"
#include "tests/support/route_test_support.h"

namespace strata::fullpipe {
namespace fs = std::filesystem;

double AteRmse(const fs::path& estimate, const fs::path& truth) {
  return eval::ComputeAte(trajectory::ReadTum(estimate), trajectory::ReadTum(truth), {})
      .translation_m.rmse;
}

BundleScore ScoreBundle(const fs::path& bundle, const fs::path& truth, double marker_limit_m) {
  BundleScore s;
  const eval::AteResult align = eval::ComputeAte(trajectory::ReadTum(bundle / "trajectory.tum"),
                                                 trajectory::ReadTum(truth / "trajectory.tum"), {});
  s.ate_rmse_m = align.translation_m.rmse;
  const Eigen::Isometry3d& t = align.reference_from_estimate;
  const Eigen::Matrix3d r = t.rotation();
  const double yaw = std::atan2(r(1, 0), r(0, 0));
  auto to_truth = [&](double x, double y) {
    return Eigen::Vector2d(std::cos(yaw) * x - std::sin(yaw) * y + t.translation().x(),
                           std::sin(yaw) * x + std::cos(yaw) * y + t.translation().y());
  };

  const auto truth_markers = markers::ReadMarkers(truth / "markers.json");
  const auto est_markers = markers::ReadMarkers(bundle / "markers.json");
  s.markers_truth = static_cast<int>(truth_markers.markers.size());
  std::map<std::string, Eigen::Vector3d> found;
  for (const auto& m : est_markers.markers) found[m.name] = t * m.position;
  for (const auto& m : truth_markers.markers) {
    const auto it = found.find(m.name);
    if (it == found.end()) {
      s.detail["markers"][m.name] = nullptr;
      continue;
    }
    const double err = (it->second - m.position).norm();
    s.detail["markers"][m.name] = {{"error_m", err}};
    s.marker_error_worst_m = std::max(s.marker_error_worst_m, err);
    s.markers_within += err <= marker_limit_m;
  }
  for (const auto& m : est_markers.markers) {
    s.markers_spurious += std::none_of(truth_markers.markers.begin(), truth_markers.markers.end(),
                                       [&](const auto& x) { return x.name == m.name; });
  }

  // Routes as tests/e2e's WardBundleRouteToEveryMarker: each path in the truth frame against the
  // shortest footprint-safe path on the true grid between the same two points.
  const auto obstacles = grid::ReadMap(truth / "obstacles.yaml");
  route::Map truth_map;
  truth_map.frame = {obstacles.resolution_m, obstacles.origin_m, obstacles.width, obstacles.height};
  truth_map.occupancy = obstacles.cells;
  route::Options shortest;
  shortest.planner.cost_weight = 0.0;
  shortest.goal_margin_m = 0.0;
  shortest.path_margin_m = 0.0;
  const auto truth_costmap = route::MakeCostmap(truth_map, shortest);
  route::Options defaults;
  const route::Map map = route::LoadMap(bundle, defaults.use_cloud);
  const auto costmap = route::MakeCostmap(map, defaults);
  for (const auto& m : est_markers.markers) {
    route::Options o = defaults;
    o.bundle = bundle;
    o.to = m.name;
    route::RouteResult path;
    try {
      path = route::PlanRoute(map, costmap, o);
    } catch (const std::exception& e) {
      s.detail["markers"][m.name]["route_error"] = e.what();
      continue;
    }
    ++s.routed;
    std::vector<Pose2> in_truth;
    for (const Pose2& p : path.poses) {
      const Eigen::Vector2d q = to_truth(p.x, p.y);
      in_truth.push_back({q.x(), q.y(), p.yaw + yaw});
    }
    const double clearance = route::test::Clearance(obstacles, in_truth);
    route::Options ref_options = shortest;
    const Pose2& a = in_truth.front();
    const Pose2& b = in_truth.back();
    ref_options.from =
        std::to_string(a.x) + "," + std::to_string(a.y) + "," + std::to_string(a.yaw);
    ref_options.to = std::to_string(b.x) + "," + std::to_string(b.y);
    const auto ref = route::PlanRoute(truth_map, truth_costmap, ref_options);
    const double excess = path.length_m / ref.length_m - 1.0;
    s.detail["markers"][m.name]["route_length_m"] = path.length_m;
    s.detail["markers"][m.name]["route_excess"] = excess;
    s.detail["markers"][m.name]["route_clearance_m"] = clearance;
    s.worst_length_excess = std::max(s.worst_length_excess, excess);
    s.min_clearance_m = std::min(s.min_clearance_m, clearance);
  }
  return s;
}

}  // namespace strata::fullpipe
