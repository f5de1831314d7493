// strata-route on the simulated ward (examples/ward.json through strata-sim): the bundle holds
// the laser-plane grid, the objects as markers and the true trajectory; the cloud's obstacle
// points are the true obstacles of the 0.02-1.5 m band that the laser plane misses. Paths are
// checked on the true obstacle grid (truth/obstacles.pgm).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "formats/grid/grid.h"
#include "formats/markers/markers.h"
#include "formats/trajectory/tum.h"
#include "stages/route/route.h"
#include "tests/support/route_test_support.h"
#include "tests/support/testing.h"

namespace strata::route {
namespace {
namespace fs = std::filesystem;
using test::Clearance;
using test::WritePcd;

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
  shortest.goal_margin_m = 0.0;
  shortest.path_margin_m = 0.0;
  const planning::Costmap truth_costmap = MakeCostmap(truth_map, shortest);
  std::printf("sim ward: %dx%d cells, %zu obstacle cells only the cloud sees\n", laser.width,
              laser.height, missed);
  for (const std::string& name : map.marker_names) {
    o.to = name;
    const RouteResult r = PlanRoute(map, costmap, o);
    // The reference goes to the route's own goal cell: a reference that picks its own goal near
    // the marker may end elsewhere and make the length comparison meaningless.
    char goal[64];
    std::snprintf(goal, sizeof goal, "%.6f,%.6f", r.goal_cell_m.x(), r.goal_cell_m.y());
    shortest.to = goal;
    const RouteResult ref = PlanRoute(truth_map, truth_costmap, shortest);
    EXPECT_LT((ref.goal_cell_m - r.goal_cell_m).norm(), 1e-6) << name;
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
  // The same map as a bundle folder through the command line (also the benchmark's bundle:
  // STRATA_ROUTE_BUNDLE=<this test's scratch folder>/bundle).
  const fs::path bundle = dir / "bundle";
  fs::create_directories(bundle);
  grid::WriteMap(laser, bundle, "grid");
  markers::MarkerSet set;
  for (size_t i = 0; i < map.marker_names.size(); ++i) {
    markers::Marker m;
    m.name = map.marker_names[i];
    m.position = map.marker_positions[i];
    m.aliases = map.places[i].aliases;
    set.markers.push_back(m);
  }
  markers::WriteMarkers(bundle / "markers.json", set);
  WriteFileAtomic(bundle / "trajectory.tum", ReadFileText(truth / "trajectory.tum"));
  WritePcd(bundle / "cloud.pcd", map.obstacle_points, {});
  const auto cli =
      testing::RunCommand(testing::ToolPath("route").string() + " " + bundle.string() +
                          " --to 'take me to the dog' --gltf --out " + (dir / "route").string());
  ASSERT_EQ(cli.exit_code, 0) << cli.output;
  const Json path = ReadJsonFile(dir / "route" / "path.json");
  EXPECT_EQ(path["destination"]["marker"]["name"], "Robot dog");
  o.to = "Robot dog";
  EXPECT_NEAR(path["length_m"].get<double>(), PlanRoute(map, costmap, o).length_m, 1e-9);
  EXPECT_GT(path["costmap"]["cloud_lethal_cells"].get<int>(), 1000);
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
