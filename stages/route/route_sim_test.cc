// strata-route on the simulated ward (examples/ward.json through strata-sim): the bundle holds
// the laser-plane grid, the objects as markers and the true trajectory; the cloud's obstacle
// points are the true obstacles of the 0.02-1.5 m band that the laser plane misses. Paths are
// checked on the true obstacle grid (truth/obstacles.pgm).
#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "common/manifest.h"
#include "formats/grid/grid.h"
#include "formats/trajectory/tum.h"
#include "stages/route/route.h"
#include "tests/support/testing.h"

namespace strata::route {
namespace {
namespace fs = std::filesystem;

// Smallest distance from the path (sampled every 1 cm) to any occupied cell's square of `g`.
double Clearance(const grid::OccupancyGrid& g, const std::vector<Pose2>& poses) {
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

TEST(RouteSim, WardPathToEveryObjectSafeOnTheTrueGridAndStoreRoomUnreachable) {
  const fs::path sim = testing::ToolPath("sim");
  if (!fs::exists(sim)) GTEST_SKIP() << "strata-sim not built";
  const fs::path dir = testing::ScratchDir();
  const auto run = testing::RunCommand(
      sim.string() + " " + (testing::SourceDir() / "examples/ward.json").string() +
      " --no-rgbd --max-duration 20 --out " + (dir / "log").string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const fs::path truth = dir / "log" / "truth";
  const grid::OccupancyGrid laser = grid::ReadMap(truth / "grid.yaml");
  const grid::OccupancyGrid obstacles = grid::ReadMap(truth / "obstacles.yaml");
  ASSERT_EQ(laser.geometry(), obstacles.geometry());
  Map map;
  map.frame = {laser.resolution_m, laser.origin_m, laser.width, laser.height};
  map.occupancy = laser.cells;
  size_t missed = 0;
  for (int y = 0; y < laser.height; ++y) {
    for (int x = 0; x < laser.width; ++x) {
      if (obstacles.at(x, y) >= 65 && laser.at(x, y) < 65) {  // seen by the camera only
        map.obstacle_points.emplace_back(laser.origin_m.x() + (x + 0.5) * laser.resolution_m,
                                         laser.origin_m.y() + (y + 0.5) * laser.resolution_m, 0.7f);
        ++missed;
      }
    }
  }
  const Json objects = ReadJsonFile(truth / "objects.json");
  for (const auto& o : objects["objects"]) {
    map.marker_names.push_back(o["name"].get<std::string>());
    map.marker_positions.emplace_back(o["centroid_m"][0].get<double>(),
                                      o["centroid_m"][1].get<double>(),
                                      o["centroid_m"][2].get<double>());
    map.places.push_back({map.marker_names.back(), o["aliases"].get<std::vector<std::string>>()});
  }
  for (const auto& p : trajectory::ReadTum(truth / "trajectory.tum")) {
    const Eigen::Matrix3d r = p.pose.rotation();
    map.trajectory.push_back(
        {p.pose.translation().x(), p.pose.translation().y(), std::atan2(r(1, 0), r(0, 0))});
  }
  ASSERT_GE(map.marker_names.size(), 5u);
  Options o;
  const planning::Costmap costmap = MakeCostmap(map, o);
  Map truth_map = map;
  truth_map.occupancy = obstacles.cells;
  truth_map.obstacle_points.clear();
  Options shortest = o;
  shortest.planner.cost_weight = 0.0;
  const planning::Costmap truth_costmap = MakeCostmap(truth_map, shortest);
  std::printf("sim ward: %dx%d cells, %zu obstacle cells only the cloud sees\n", laser.width,
              laser.height, missed);
  for (const std::string& name : map.marker_names) {
    o.to = name;
    shortest.to = name;
    const RouteResult r = PlanRoute(map, costmap, o);
    const RouteResult ref = PlanRoute(truth_map, truth_costmap, shortest);
    const double clearance = Clearance(obstacles, r.poses);
    std::printf(
        "sim route %-11s length %.3f m, shortest safe %.3f m (%+.2f %%), clearance %.3f m\n",
        name.c_str(), r.length_m, ref.length_m, 100.0 * (r.length_m / ref.length_m - 1.0),
        clearance);
    EXPECT_EQ(r.marker_name, name);
    EXPECT_GT(clearance, o.costmap.footprint_radius_m) << name;
    EXPECT_LE(r.length_m, 1.05 * ref.length_m) << name;
  }
  // Laser only (the cloud ignored): the furniture the laser plane misses is driven into.
  Map laser_only = map;
  laser_only.obstacle_points.clear();
  const planning::Costmap laser_costmap = MakeCostmap(laser_only, o);
  int collisions = 0;
  for (const std::string& name : map.marker_names) {
    o.to = name;
    try {
      const RouteResult r = PlanRoute(laser_only, laser_costmap, o);
      const double clearance = Clearance(obstacles, r.poses);
      collisions += clearance <= o.costmap.footprint_radius_m;
      std::printf("sim laser-only route %-11s clearance on the true grid %.3f m\n", name.c_str(),
                  clearance);
    } catch (const Error& e) {
      std::printf("sim laser-only route %-11s failed: %s\n", name.c_str(), e.what());
    }
  }
  std::printf("sim laser-only: %d of %zu routes touch furniture the laser misses\n", collisions,
              map.marker_names.size());
  EXPECT_GE(collisions, 1);  // so the cloud's obstacle points are what keeps the routes above clear
  // The store room in the middle of the corridor loop has no door.
  o.to = "9.0,6.5";
  try {
    PlanRoute(map, costmap, o);
    FAIL() << "the closed store room was reached";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("is unreachable"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace strata::route
