#include "stages/rasterize/rasterize.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "formats/posegraph/posegraph.h"
#include "formats/trajectory/tum.h"
#include "stages/eval/eval.h"
#include "tests/support/test_world.h"
#include "tests/support/testing.h"

namespace strata::rasterize {
namespace {
namespace tw = scan_matching::testworld;
namespace fs = std::filesystem;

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
  tw::WriteLaserLog(dir / "log", tw::SimulateLaserLog(world, tw::Laser(), truth, truth, 1.0, 0, 0));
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

// Several sessions: a joint graph (node id = session * 2^32 + scan index) over two logs of one
// loop, the second recorded in its own frame, gives the grid one log holding both sessions' scans
// in order would give, and a trajectory per session in the map frame.
TEST(Rasterize, JointGraphOfTwoSessionsIsOneGridInTheMapFrame) {
  const auto dir = testing::ScratchDir();
  const tw::World world = tw::LoopWorld();
  const auto truth = tw::LoopTrajectory(0.5, 0.2);
  ASSERT_GE(truth.size(), 100u);
  const std::vector<Pose2> first(truth.begin(), truth.begin() + 60);
  const std::vector<Pose2> second(truth.begin() + 40, truth.begin() + 100);
  log::LogInfo info;
  info.name = "loop";
  info.source = "test";
  info.laser = tw::Laser();
  info.has_odometry = true;
  // A log of `poses` (map frame) whose odometry is in the frame of its first pose.
  auto write_log = [&](const fs::path& path, const std::vector<std::vector<Pose2>>& parts) {
    log::LogWriter w(path, info);
    double stamp = 1.0;
    for (const auto& poses : parts) {
      for (const Pose2& p : poses) {
        w.AddOdometry({stamp, Between(poses.front(), p)});
        w.AddScan({stamp, tw::Simulate(world, tw::Laser(), p)});
        stamp += 0.1;
      }
    }
    w.Finish();
  };
  write_log(dir / "s0", {first});
  write_log(dir / "s1", {second});
  write_log(dir / "both", {first, second});
  // Every scan a keyframe at its true pose.
  posegraph::Graph joint, together;
  for (int64_t session = 0; session < 2; ++session) {
    const auto& poses = session == 0 ? first : second;
    for (size_t i = 0; i < poses.size(); ++i) {
      posegraph::Node n;
      n.id = (session << 32) + static_cast<int64_t>(i);
      n.stamp = 1.0 + 0.1 * i;
      n.pose2 = poses[i];
      joint.nodes.push_back(n);
      n.id = static_cast<int64_t>(session * first.size() + i);
      n.stamp = 1.0 + 0.1 * n.id;
      together.nodes.push_back(n);
    }
  }
  Manifest m;
  m.tool = "test";
  posegraph::WriteGraphFolder(dir / "joint", joint, m);
  posegraph::WriteGraphFolder(dir / "together", together, m);
  Options o;
  o.graph = dir / "joint";
  o.log = dir / "s0";
  o.session_logs = {dir / "s1"};
  o.out = dir / "a";
  EXPECT_EQ(rasterize::Run(o, "strata-rasterize").scans, 120);
  Options one = o;
  one.graph = dir / "together";
  one.log = dir / "both";
  one.session_logs.clear();
  one.out = dir / "b";
  rasterize::Run(one, "strata-rasterize");
  for (const char* f : {"grid.pgm", "grid.yaml", "grid.exr", "costmap.pgm", "preview.png"}) {
    EXPECT_EQ(Sha256OfFile(dir / "a" / f), Sha256OfFile(dir / "b" / f)) << f;
  }
  const trajectory::Trajectory t0 = trajectory::ReadTum(dir / "a/trajectory.tum");
  const trajectory::Trajectory t1 = trajectory::ReadTum(dir / "a/trajectory.session1.tum");
  ASSERT_EQ(t0.size(), 60u);
  ASSERT_EQ(t1.size(), 60u);
  EXPECT_NEAR(t1[17].pose.translation().x(), second[17].x, 1e-9);
  EXPECT_NEAR(t1[17].pose.translation().y(), second[17].y, 1e-9);
  const Json manifest = ReadJsonFile(dir / "a/manifest.json");
  ASSERT_EQ(manifest.at("sessions").size(), 2u);
  EXPECT_EQ(manifest.at("sessions")[1].at("nodes"), 60);
  EXPECT_EQ(manifest.at("inputs").size(), 3u);  // the graph and both logs

  // A session the graph does not hold (one strata-align left out) adds nothing and says so.
  posegraph::Graph only_first = joint;
  only_first.nodes.resize(first.size());
  posegraph::WriteGraphFolder(dir / "only_first", only_first, m);
  o.graph = dir / "only_first";
  o.out = dir / "c";
  EXPECT_EQ(rasterize::Run(o, "strata-rasterize").scans, 60);
  EXPECT_FALSE(fs::exists(dir / "c/trajectory.session1.tum"));
  EXPECT_FALSE(ReadJsonFile(dir / "c/manifest.json").at("sessions")[1].at("in_graph").get<bool>());

  // Bad input: a node of a session without a log; a session's node not a scan of its log.
  posegraph::Graph third = joint;
  third.nodes.back().id = (int64_t{2} << 32) + 5;
  posegraph::WriteGraphFolder(dir / "third", third, m);
  o.graph = dir / "third";
  o.out = dir / "d";
  EXPECT_CONTAINS(testing::ErrorMessage([&] { rasterize::Run(o, "strata-rasterize"); }),
                  "belongs to session 2 (id >> 32) but 2 logs were given");
  posegraph::Graph late = joint;
  late.nodes.back().stamp = 99.0;
  posegraph::WriteGraphFolder(dir / "late", late, m);
  o.graph = dir / "late";
  EXPECT_CONTAINS(testing::ErrorMessage([&] { rasterize::Run(o, "strata-rasterize"); }),
                  "the graph was not built from this log");
  o.graph = dir / "joint";
  o.session_logs.clear();
  EXPECT_THROW(rasterize::Run(o, "strata-rasterize"), Error);  // session 1's ids as scans of s0
  EXPECT_FALSE(fs::exists(dir / "d/manifest.json"));
}

}  // namespace
}  // namespace strata::rasterize
