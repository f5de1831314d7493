#include "stages/rasterize/rasterize.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "common/file_io.h"
#include "formats/posegraph/posegraph.h"
#include "formats/trajectory/tum.h"
#include "stages/eval/eval.h"
#include "tests/support/test_world.h"
#include "tests/support/testing.h"

namespace strata::rasterize {
namespace {
namespace tw = scan_matching::testworld;

double DistanceToWorld(const tw::World& world, const Eigen::Vector2d& p) {
  double best = 1e9;
  for (const auto& s : world) {
    const Eigen::Vector2d e = s.b - s.a;
    const double t = std::clamp((p - s.a).dot(e) / e.squaredNorm(), 0.0, 1.0);
    best = std::min(best, (s.a + t * e - p).norm());
  }
  return best;
}

TEST(Rasterize, WallsAreOccupiedAndSingleFromTruePoses) {
  const tw::World world = tw::LoopWorld();
  const auto truth = tw::LoopTrajectory(1.0, 0.2);
  Options o;
  std::vector<std::vector<Beam>> beams;
  for (const Pose2& p : truth) {
    beams.push_back(ScanBeams({0.0, tw::Simulate(world, tw::Laser(), p)}, tw::Laser(), p, o));
  }
  LogOddsGrid grid(BoundsOf(beams, o), o);
  for (const auto& b : beams) grid.AddScan(b);
  const grid::OccupancyGrid occ = grid.Occupancy();
  int64_t occupied = 0, near_wall = 0, free_cells = 0, free_near_wall = 0;
  for (int y = 0; y < occ.height; ++y) {
    for (int x = 0; x < occ.width; ++x) {
      const Eigen::Vector2d c = occ.origin_m + occ.resolution_m * Eigen::Vector2d(x + 0.5, y + 0.5);
      const double d = DistanceToWorld(world, c);
      if (occ.at(x, y) >= 65) {
        ++occupied;
        if (d <= 0.05) ++near_wall;  // within one cell of a wall: walls are single and sharp
      } else if (occ.at(x, y) >= 0 && occ.at(x, y) <= 25) {
        ++free_cells;
        if (d < 0.02) ++free_near_wall;
      }
    }
  }
  EXPECT_GT(occupied, 1500);
  EXPECT_GT(static_cast<double>(near_wall) / occupied, 0.99) << near_wall << " / " << occupied;
  EXPECT_GT(free_cells, 50000);
  EXPECT_LT(static_cast<double>(free_near_wall) / free_cells, 0.005);
  // Corridor centre free; inside the block (never seen) unknown.
  auto at = [&](double wx, double wy) {
    return occ.at(static_cast<int>((wx - occ.origin_m.x()) / occ.resolution_m),
                  static_cast<int>((wy - occ.origin_m.y()) / occ.resolution_m));
  };
  EXPECT_GE(at(8.0, -1.2), 0);
  EXPECT_LE(at(8.0, -1.2), 5);
  EXPECT_EQ(at(8.0, 4.0), -1);
  // The grid agrees with itself, and a shifted copy of it much less.
  using eval::CompareGrids;
  EXPECT_DOUBLE_EQ(CompareGrids(occ, occ).agreement, 1.0);
  grid::OccupancyGrid shifted = occ;
  shifted.origin_m += Eigen::Vector2d(0.3, 0.3);
  EXPECT_LT(CompareGrids(shifted, occ, 1).occupied_recall, 0.3);
  EXPECT_LT(CompareGrids(shifted, occ, 1).agreement, 0.99);
  EXPECT_GT(CompareGrids(occ, occ, 1).occupied_recall, 0.999);
}

TEST(Rasterize, NoReturnBeamsMarkFreeSpaceOnlyUpToTheFreeRange) {
  Options o;
  o.no_return_free_m = 3.0;
  log::LaserCalibration laser = tw::Laser();
  const log::LaserScan scan{0.0, std::vector<float>(361, std::numeric_limits<float>::infinity())};
  const std::vector<Beam> beams = ScanBeams(scan, laser, {0, 0, 0}, o);
  ASSERT_EQ(beams.size(), 361u);
  LogOddsGrid grid(BoundsOf({beams}, o), o);
  grid.AddScan(beams);
  const grid::OccupancyGrid occ = grid.Occupancy();
  auto at = [&](double wx, double wy) {
    return occ.at(static_cast<int>(std::floor((wx - occ.origin_m.x()) / occ.resolution_m)),
                  static_cast<int>(std::floor((wy - occ.origin_m.y()) / occ.resolution_m)));
  };
  EXPECT_EQ(at(2.5, 0.02), 40);                 // one miss: p = 1 / (1 + e^0.4) = 0.40
  EXPECT_EQ(at(3.3, 0.02), -1);                 // beyond the free range: unknown
  for (int8_t c : occ.cells) EXPECT_LT(c, 65);  // no return never makes an obstacle
}

TEST(Rasterize, ScanPosesComposeKeyframesWithOdometry) {
  std::vector<log::LaserScan> scans(5);
  std::vector<log::OdometrySample> odom;
  for (int i = 0; i < 5; ++i) {
    scans[i].stamp = 10.0 + i;
    odom.push_back({10.0 + i, {0.5 * i, 0.0, 0.1 * i}});
  }
  // Keyframes 0 and 3; the map is rotated by 90 degrees relative to odometry.
  const std::vector<Pose2> poses =
      ScanPoses({0, 3}, {10.0, 13.0}, {{1, 1, 1.5707963267948966}, {1, 2.5, 1.8707963267948966}},
                scans, odom, "g");
  ASSERT_EQ(poses.size(), 5u);
  EXPECT_NEAR(poses[1].x, 1.0, 1e-12);
  EXPECT_NEAR(poses[1].y, 1.5, 1e-12);
  EXPECT_NEAR(poses[3].y, 2.5, 1e-12);
  EXPECT_NEAR(poses[4].yaw, 1.9707963267948966, 1e-12);
  try {
    ScanPoses({0, 3}, {10.0, 13.5}, {{}, {}}, scans, odom, "g.pgr");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("the graph was not built from this log"),
              std::string::npos);
  }
  EXPECT_THROW(ScanPoses({7}, {10.0}, {{}}, scans, odom, "g"), Error);
}

TEST(Rasterize, RunWritesNav2LoadableLayersDeterministically) {
  const auto dir = testing::ScratchDir();
  const tw::World world = tw::LoopWorld();
  auto truth = tw::LoopTrajectory(0.5, 0.2);
  truth.resize(60);
  log::LogInfo info;
  info.name = "loop";
  info.source = "test";
  info.laser = tw::Laser();
  info.has_odometry = true;
  {
    log::LogWriter w(dir / "log", info);
    for (size_t i = 0; i < truth.size(); ++i) {
      w.AddOdometry({1.0 + 0.1 * i, truth[i]});
      w.AddScan({1.0 + 0.1 * i, tw::Simulate(world, tw::Laser(), truth[i])});
    }
    w.Finish();
  }
  posegraph::Graph g;
  for (size_t i = 0; i < truth.size(); i += 10) {
    posegraph::Node n;
    n.id = static_cast<int64_t>(i);
    n.stamp = 1.0 + 0.1 * i;
    n.pose2 = truth[i];
    g.nodes.push_back(n);
  }
  Manifest m;
  m.tool = "test";
  posegraph::WriteGraphFolder(dir / "graph", g, m);
  Options o;
  o.graph = dir / "graph";
  o.log = dir / "log";
  o.out = dir / "a";
  const Stats s = rasterize::Run(o, "strata-rasterize");
  EXPECT_EQ(s.scans, 60);
  o.out = dir / "b";
  rasterize::Run(o, "strata-rasterize");
  for (const char* f : {"grid.pgm", "grid.yaml", "grid.exr", "costmap.pgm", "costmap.yaml",
                        "trajectory.tum", "preview.png", "manifest.json"}) {
    EXPECT_EQ(Sha256OfFile(dir / "a" / f), Sha256OfFile(dir / "b" / f)) << f;
  }
  const grid::OccupancyGrid loaded = grid::ReadMap(dir / "a/grid.yaml");
  const grid::OccupancyGrid costmap = grid::ReadCostmap(dir / "a/costmap.yaml");
  const grid::FloatLayer p = grid::ReadLayerExr(dir / "a/grid.exr");
  ASSERT_EQ(costmap.cells.size(), loaded.cells.size());
  ASSERT_EQ(p.values.size(), loaded.cells.size());
  int64_t lethal_on_occupied = 0, occupied = 0;
  for (size_t i = 0; i < loaded.cells.size(); ++i) {
    if (loaded.cells[i] == 100) {
      ++occupied;
      if (costmap.cells[i] == grid::kCostmapCellLethal) ++lethal_on_occupied;
      EXPECT_GE(p.values[i], 0.645f);  // cell = round(100 p) >= 65
    }
    if (loaded.cells[i] == 0) EXPECT_LT(p.values[i], 0.255f);
    if (loaded.cells[i] == -1)
      EXPECT_TRUE(p.values[i] == -1.0f || (p.values[i] > 0.25f && p.values[i] < 0.65f));
  }
  EXPECT_GT(occupied, 300);
  EXPECT_EQ(lethal_on_occupied, occupied);
  // The trajectory has every scan with the log's stamps, and the true poses of the keyframes.
  const trajectory::Trajectory t = trajectory::ReadTum(dir / "a/trajectory.tum");
  ASSERT_EQ(t.size(), 60u);
  EXPECT_EQ(t[37].stamp, 1.0 + 0.1 * 37);
  EXPECT_NEAR(t[37].pose.translation().x(), truth[37].x, 1e-9);  // odometry is exact here
  EXPECT_NEAR(t[50].pose.translation().y(), truth[50].y, 1e-9);

  // Bad input: a graph from another log, a missing graph; no manifest written.
  o.out = dir / "c";
  g.nodes[1].stamp = 99.0;
  posegraph::WriteGraphFolder(dir / "graph2", g, m);
  o.graph = dir / "graph2";
  EXPECT_THROW(rasterize::Run(o, "strata-rasterize"), Error);
  o.graph = dir / "nothing";
  EXPECT_THROW(rasterize::Run(o, "strata-rasterize"), Error);
  EXPECT_FALSE(std::filesystem::exists(dir / "c/manifest.json"));
}

}  // namespace
}  // namespace strata::rasterize
