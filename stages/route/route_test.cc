// strata-route on hand-built bundles that reproduce the simulated ward's situations: rooms off a
// corridor, markers on objects, a room closed by a wall, and a counter top the laser plane misses.
#include "stages/route/route.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "formats/grid/grid.h"
#include "formats/markers/markers.h"
#include "formats/trajectory/tum.h"
#include "tests/support/route_test_support.h"
#include "tests/support/testing.h"

namespace strata::route {
namespace {
namespace fs = std::filesystem;
using test::Clearance;
using test::WritePcd;

constexpr double kRes = 0.05;

struct World {
  grid::OccupancyGrid laser;  // what the bundle's grid holds (the laser plane)
  grid::OccupancyGrid truth;  // every obstacle in the wheelchair's height band
  std::vector<Eigen::Vector3f> cloud_obstacles;
  markers::MarkerSet markers;
};

void Box(grid::OccupancyGrid& g, double x0, double y0, double x1, double y1, int8_t v) {
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      const double cx = g.origin_m.x() + (x + 0.5) * kRes, cy = g.origin_m.y() + (y + 0.5) * kRes;
      if (cx >= x0 && cx <= x1 && cy >= y0 && cy <= y1) g.at(x, y) = v;
    }
  }
}

markers::Marker MakeMarker(const std::string& name, double x, double y,
                           std::vector<std::string> aliases) {
  markers::Marker m;
  m.name = name;
  m.position = {x, y, 0.5};
  m.observations = 3;
  m.aliases = std::move(aliases);
  return m;
}

// A 20 m x 12 m ward: a corridor (y 5..7) with three rooms above and two below, 1 m doors, a
// closed store room (no door) in the lower right, objects standing in the rooms, and a counter
// top over the corridor's west end that the laser does not see.
World MakeWard() {
  World w;
  grid::OccupancyGrid g;
  g.resolution_m = kRes;
  g.origin_m = {-1.0, -1.0};
  g.width = 440;
  g.height = 280;
  g.cells.assign(static_cast<size_t>(g.width) * g.height, grid::kUnknown);
  Box(g, 0, 0, 20, 12, grid::kFree);
  auto wall = [&](double x0, double y0, double x1, double y1) {
    Box(g, x0, y0, x1, y1, grid::kOccupied);
  };
  wall(-0.1, -0.1, 20.1, 0.0);  // outer walls
  wall(-0.1, 12.0, 20.1, 12.1);
  wall(-0.1, -0.1, 0.0, 12.1);
  wall(20.0, -0.1, 20.1, 12.1);
  // Corridor walls with doors.
  wall(0, 4.9, 2.5, 5.0), wall(3.5, 4.9, 9.5, 5.0), wall(10.5, 4.9, 20, 5.0);
  wall(0, 7.0, 4.5, 7.1), wall(5.5, 7.0, 10.5, 7.1), wall(11.5, 7.0, 16.5, 7.1);
  wall(17.5, 7.0, 20, 7.1);
  // Room partitions.
  wall(7.0, 7.0, 7.1, 12), wall(14.0, 7.0, 14.1, 12);  // three rooms above
  wall(13.0, 0, 13.1, 5.0);                            // two rooms below
  // The closed store room in the lower right: x 16..20, y 0..5, no door. Its inside is unknown
  // (the wheelchair never saw it), as the simulator's true grid marks closed rooms.
  wall(16.0, 0, 16.1, 5.0);
  Box(g, 16.1, 0.0, 20.0, 4.9, grid::kUnknown);
  // Objects (cabinets) standing in the rooms: the markers sit on them.
  wall(2.0, 10.8, 2.8, 11.6);    // room 1: Baxter on its stand
  wall(9.0, 9.0, 9.6, 9.6);      // room 2: robot dog on a box in the middle
  wall(18.8, 10.5, 19.6, 11.6);  // room 3: fly robot on a shelf
  wall(6.0, 0.3, 6.8, 1.0);      // lower left room: fox robot on a cabinet
  w.truth = g;
  w.laser = g;
  // A counter top 0.75 m high overhanging the corridor from its south wall (x 1.0..2.2, y
  // 5.0..5.7) with no legs: the laser plane (0.3 m) passes under it, the truth has it.
  Box(w.truth, 1.0, 5.0, 2.2, 5.7, grid::kOccupied);
  for (double x = 1.0; x <= 2.2 + 1e-9; x += 0.025) {
    for (double y = 5.0; y <= 5.7 + 1e-9; y += 0.025) w.cloud_obstacles.emplace_back(x, y, 0.75f);
  }
  w.markers.markers = {
      MakeMarker("Baxter", 2.4, 11.2, {"baxter robot"}),
      MakeMarker("Robot dog", 9.3, 9.3, {"dog"}),
      MakeMarker("Fly robot", 19.2, 11.0, {"drone"}),
      MakeMarker("Fox robot", 6.4, 0.65, {"fox"}),
      MakeMarker("Robot fish", 18.0, 2.5, {"fish"}),  // in the closed store room
      MakeMarker("Kitchen counter", 1.6, 5.35, {}),   // on the counter top in the corridor
  };
  return w;
}

fs::path WriteBundle(const fs::path& dir, const World& w, bool with_cloud = true) {
  fs::create_directories(dir);
  grid::WriteMap(w.laser, dir, "grid");
  markers::WriteMarkers(dir / "markers.json", w.markers);
  trajectory::Trajectory t;
  for (int i = 0; i <= 10; ++i) {  // driving east along the corridor, ending at (4, 6)
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.translation() = Eigen::Vector3d(3.0 + 0.1 * i, 6.0, 0.0);
    t.push_back({100.0 + i, pose});
  }
  trajectory::WriteTum(dir / "trajectory.tum", t);
  // Ground points everywhere in the corridor do not become obstacles.
  std::vector<Eigen::Vector3f> ground;
  for (double x = 0.2; x < 19.8; x += 0.5) ground.emplace_back(x, 6.0f, 0.0f);
  if (with_cloud) WritePcd(dir / "cloud.pcd", w.cloud_obstacles, ground);
  return dir;
}

Map MapOf(const grid::OccupancyGrid& g, const World& w, bool cloud) {
  Map map;
  map.frame = {g.resolution_m, g.origin_m, g.width, g.height};
  map.occupancy = g.cells;
  if (cloud) map.obstacle_points = w.cloud_obstacles;
  for (const auto& m : w.markers.markers) {
    map.marker_names.push_back(m.name);
    map.marker_positions.push_back(m.position);
    map.places.push_back({m.name, m.aliases});
  }
  map.trajectory = {{4.0, 6.0, 0.0}};
  return map;
}

TEST(Route, PathToEveryMarkerIsSafeOnTheTrueGridAndNearTheShortest) {
  const World w = MakeWard();
  const Map bundle_map = MapOf(w.laser, w, /*cloud=*/true);
  const Map truth_map = MapOf(w.truth, w, /*cloud=*/false);
  Options o;
  const planning::Costmap costmap = MakeCostmap(bundle_map, o);
  // The reference: the shortest footprint-safe path on the true grid (cost weight 0, smoothed).
  Options shortest = o;
  shortest.planner.cost_weight = 0.0;
  shortest.goal_margin_m = 0.0;
  shortest.path_margin_m = 0.0;
  const planning::Costmap truth_costmap = MakeCostmap(truth_map, shortest);
  int routed = 0;
  for (const auto& m : w.markers.markers) {
    if (m.name == "Robot fish") continue;  // closed room: below
    o.to = m.name;
    shortest.to = m.name;
    const RouteResult r = PlanRoute(bundle_map, costmap, o);
    const RouteResult ref = PlanRoute(truth_map, truth_costmap, shortest);
    EXPECT_EQ(r.marker_name, m.name);
    EXPECT_GT(Clearance(w.truth, r.poses), o.costmap.footprint_radius_m) << m.name;
    EXPECT_LE(r.length_m, 1.05 * ref.length_m) << m.name;
    EXPECT_LT(r.goal_distance_m, 0.9 + o.goal_margin_m) << m.name;  // beside its object
    std::printf("route %-14s length %.3f m, shortest safe %.3f m (%+.2f %%), clearance %.3f m\n",
                m.name.c_str(), r.length_m, ref.length_m, 100.0 * (r.length_m / ref.length_m - 1.0),
                Clearance(w.truth, r.poses));
    ++routed;
  }
  EXPECT_EQ(routed, 5);
}

TEST(Route, GoalBehindClosedWallIsUnreachable) {
  const World w = MakeWard();
  const Map map = MapOf(w.laser, w, true);
  Options o;
  o.to = "the fish";
  const planning::Costmap costmap = MakeCostmap(map, o);
  try {
    PlanRoute(map, costmap, o);
    FAIL() << "expected unreachable";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'Robot fish' at (18.000, 2.500) is unreachable"),
              std::string::npos)
        << e.what();
  }
  // The same with unknown space treated as free: still behind the wall.
  o.unknown = "free";
  EXPECT_THROW(PlanRoute(map, MakeCostmap(map, o), o), Error);
  // Coordinates in the closed room too.
  o.to = "18.0,1.0";
  EXPECT_THROW(PlanRoute(map, MakeCostmap(map, o), o), Error);
}

TEST(Route, CounterTopTheLaserMissesIsAvoidedThroughTheCloud) {
  const World w = MakeWard();
  Options o;
  o.from = "0.5,5.5,0";  // west of the counter, east-bound along the corridor
  o.to = "3.0,5.5";
  for (const bool cloud : {true, false}) {
    const Map map = MapOf(w.laser, w, cloud);
    planning::CostmapStats stats;
    const planning::Costmap costmap = MakeCostmap(map, o, &stats);
    const RouteResult r = PlanRoute(map, costmap, o);
    const double clearance = Clearance(w.truth, r.poses);
    std::printf("table: cloud %d, %zu cloud cells, path %.3f m, clearance to the counter %.3f m\n",
                cloud, stats.cloud_lethal_cells, r.length_m, clearance);
    if (cloud) {
      EXPECT_GT(stats.cloud_lethal_cells, 300u);
      EXPECT_GT(clearance, o.costmap.footprint_radius_m);
    } else {
      EXPECT_EQ(clearance, 0.0);  // straight under the counter top: a collision
    }
  }
}

// The goal's margin for map error: the map holds the counter top 0.12 m short of its true north
// edge (as the ward's kitchen table top, which neither sensor sees in full). The nearest
// footprint-safe goal then has less than the footprint's clearance on the true grid; the goal
// that keeps the default 0.15 m margin has more. A margin no cell in reach keeps falls back to
// the nearest footprint-safe goal, and says so.
TEST(Route, GoalKeepsAMarginFromASupportTheMapHoldsShort) {
  World w = MakeWard();
  std::erase_if(w.cloud_obstacles, [](const Eigen::Vector3f& p) { return p.y() > 5.58f; });
  const Map map = MapOf(w.laser, w, true);
  Options o;
  o.to = "Kitchen counter";
  const planning::Costmap costmap = MakeCostmap(map, o);
  auto goal_clearance = [&](const RouteResult& r) {
    const Pose2 g{r.goal_cell_m.x(), r.goal_cell_m.y(), 0.0};
    return Clearance(w.truth, {g, g});
  };
  const RouteResult kept = PlanRoute(map, costmap, o);
  o.goal_margin_m = 0.0;
  const RouteResult bare = PlanRoute(map, costmap, o);
  o.goal_margin_m = 1.9;  // only cells 1 m from every obstacle: none within 1.2 m of the counter
  o.goal.max_distance_m = 1.2;
  const RouteResult unkeepable = PlanRoute(map, costmap, o);
  std::printf("counter goal: margin 0.15 m: true clearance %.3f m; no margin: %.3f m\n",
              goal_clearance(kept), goal_clearance(bare));
  EXPECT_TRUE(kept.goal_margin_kept);
  EXPECT_GT(goal_clearance(kept), o.costmap.footprint_radius_m);
  EXPECT_GT(Clearance(w.truth, kept.poses), o.costmap.footprint_radius_m);
  EXPECT_LT(goal_clearance(bare), o.costmap.footprint_radius_m);
  EXPECT_GT(kept.goal_distance_m, bare.goal_distance_m + 0.1);
  EXPECT_FALSE(unkeepable.goal_margin_kept);
  EXPECT_EQ(unkeepable.goal_cell_m, bare.goal_cell_m);
}

TEST(Route, DijkstraAndAStarAgree) {
  const World w = MakeWard();
  const Map map = MapOf(w.laser, w, true);
  Options o;
  const planning::Costmap costmap = MakeCostmap(map, o);
  for (const char* name : {"Baxter", "Fly robot", "fox"}) {
    o.to = name;
    o.planner.astar = false;
    const RouteResult d = PlanRoute(map, costmap, o);
    o.planner.astar = true;
    const RouteResult a = PlanRoute(map, costmap, o);
    EXPECT_NEAR(a.grid_path.cost, d.grid_path.cost, 1e-9 * d.grid_path.cost) << name;
    EXPECT_LT(a.grid_path.expanded, d.grid_path.expanded) << name;
  }
}

std::string Slurp(const fs::path& p) { return ReadFileText(p); }

TEST(RouteTool, WritesVersionedPathPreviewAndManifestDeterministically) {
  const fs::path dir = testing::ScratchDir();
  const fs::path bundle = WriteBundle(dir / "bundle", MakeWard());
  const std::string tool = testing::ToolPath("route").string();
  for (const char* out : {"out1", "out2"}) {
    const auto r =
        testing::RunCommand(tool + " " + bundle.string() + " --to 'the robot dogs' --out " +
                            (dir / out).string() + " --gltf");
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  for (const char* f :
       {"path.json", "route.png", "map.glb", "costmap.pgm", "costmap.yaml", "manifest.json"}) {
    EXPECT_EQ(Slurp(dir / "out1" / f), Slurp(dir / "out2" / f)) << f;
  }
  const Json path = ReadJsonFile(dir / "out1" / "path.json");
  EXPECT_EQ(path["format"], "strata.path");
  EXPECT_EQ(path["version"], 1);
  EXPECT_EQ(path["destination"]["marker"]["name"], "Robot dog");
  EXPECT_EQ(path["start"]["source"], "trajectory");
  EXPECT_NEAR(path["start"]["pose"][0].get<double>(), 4.0, 1e-9);
  EXPECT_GT(path["poses"].size(), 2u);
  EXPECT_GT(path["length_m"].get<double>(), 5.0);
  const Manifest manifest = ReadManifest(dir / "out1", "strata.route", {1});
  EXPECT_EQ(manifest.File("path", dir / "out1").sha256, Sha256OfFile(dir / "out1" / "path.json"));
  const grid::OccupancyGrid costmap = grid::ReadCostmap(dir / "out1" / "costmap.yaml");
  EXPECT_EQ(costmap.width, 440);
  EXPECT_EQ(costmap.at(19, 19), grid::kCostmapCellLethal);  // the outer walls meet here
  // A marker as the start.
  const auto from =
      testing::RunCommand(tool + " " + bundle.string() + " --from Baxter --to fox --astar --out " +
                          (dir / "out3").string());
  ASSERT_EQ(from.exit_code, 0) << from.output;
  const Json from_path = ReadJsonFile(dir / "out3" / "path.json");
  EXPECT_EQ(from_path["start"]["source"], "marker");
  EXPECT_EQ(from_path["planner"], "astar");
  EXPECT_EQ(from_path["destination"]["marker"]["name"], "Fox robot");
  EXPECT_NEAR(from_path["poses"][0][1].get<double>(), 11.2, 0.9);  // beside Baxter's stand
  const std::string png = Slurp(dir / "out1" / "route.png");
  EXPECT_EQ(png.substr(1, 3), "PNG");
  const std::string glb = Slurp(dir / "out1" / "map.glb");
  EXPECT_EQ(glb.substr(0, 4), "glTF");
  EXPECT_NE(glb.find("\"path\""), std::string::npos);
  // Khronos' validator on map.glb, when Node and the viewer's npm packages are installed.
  const fs::path validate = testing::SourceDir() / "tests/gltf/validate.mjs";
  if (fs::exists(validate) &&
      fs::exists(testing::SourceDir() / "viewer/node_modules/gltf-validator") &&
      testing::RunCommand("command -v node").exit_code == 0) {
    const auto v = testing::RunCommand("node '" + validate.string() + "' '" +
                                       (dir / "out1" / "map.glb").string() + "'");
    ASSERT_EQ(v.exit_code, 0) << v.output;
    const Json report = ParseJson(v.output.substr(v.output.find('{')), "validator output");
    EXPECT_EQ(report["errors"], 0) << v.output;
    EXPECT_EQ(report["warnings"], 0) << v.output;
  } else {
    std::printf("gltf-validator not installed: map.glb not validated\n");
  }
}

TEST(RouteTool, BadDestinationsFailWithCandidatesAndWriteNothing) {
  const fs::path dir = testing::ScratchDir();
  const fs::path bundle = WriteBundle(dir / "bundle", MakeWard());
  const std::string tool = testing::ToolPath("route").string() + " " + bundle.string();
  struct Case {
    std::string args;
    int code;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"--to garage", 1, "unknown destination 'garage'"},
      {"--to robot", 1, "is ambiguous"},
      {"--to fish", 1, "is unreachable"},
      {"--to 500,3", 1, "outside the grid"},
      {"--to dog --from 18,2,0", 1, "has no free cell"},  // a start in the closed room
      {"", 2, "exactly one of --to"},
      {"--to dog --unknown maybe", 2, "unknown"},
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    const fs::path out = dir / ("out" + std::to_string(i));
    const auto r = testing::RunCommand(tool + " " + cases[i].args + " --out " + out.string());
    EXPECT_EQ(r.exit_code, cases[i].code) << cases[i].args << "\n" << r.output;
    EXPECT_NE(r.output.find(cases[i].message), std::string::npos) << cases[i].args << "\n"
                                                                  << r.output;
    EXPECT_FALSE(fs::exists(out / "path.json")) << cases[i].args;
  }
  // Candidates are listed.
  const auto r = testing::RunCommand(tool + " --to garage --out " + (dir / "x").string());
  EXPECT_NE(r.output.find("'Fox robot' (fox)"), std::string::npos) << r.output;
}

// A RIFF/WAVE file: "fmt " with the given layout, then `data` bytes (`data_size` as declared).
std::string Wav(uint16_t format, uint16_t channels, uint32_t rate, uint16_t bits,
                const std::string& data, uint32_t data_size) {
  auto u32 = [](uint32_t v) {
    return std::string{char(v), char(v >> 8), char(v >> 16), char(v >> 24)};
  };
  auto u16 = [](uint16_t v) { return std::string{char(v), char(v >> 8)}; };
  const std::string fmt = u16(format) + u16(channels) + u32(rate) +
                          u32(rate * channels * bits / 8) + u16(channels * bits / 8) + u16(bits);
  const std::string body =
      "WAVE" + std::string("fmt ") + u32(16) + fmt + "data" + u32(data_size) + data;
  return "RIFF" + u32(static_cast<uint32_t>(body.size())) + body;
}

TEST(ReadCommandWav, ReadsPcmAndRefusesOtherLayoutsNamingOffsets) {
  const fs::path dir = testing::ScratchDir();
  auto error_of = [&](const std::string& bytes) {
    WriteFileAtomic(dir / "x.wav", bytes);
    try {
      ReadCommandWav(dir / "x.wav", 30.0);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("read");
  };
  WriteFileAtomic(dir / "ok.wav", Wav(1, 1, 16000, 16, std::string("\x01\x00\xff\xff", 4), 4));
  const Pcm16 ok = ReadCommandWav(dir / "ok.wav", 30.0);
  ASSERT_EQ(ok.samples.size(), 2u);
  EXPECT_EQ(ok.samples[0], 1);
  EXPECT_EQ(ok.samples[1], -1);
  EXPECT_NE(error_of(Wav(3, 1, 16000, 32, "", 0)).find("offset 20: audio format 3"),
            std::string::npos);
  EXPECT_NE(error_of(Wav(1, 1, 8000, 16, "", 0)).find("offset 24: sample rate 8000 Hz"),
            std::string::npos);
  EXPECT_NE(error_of(Wav(1, 2, 16000, 16, "", 0)).find("offset 22: 2 channels"), std::string::npos);
  EXPECT_NE(error_of(Wav(1, 1, 16000, 8, "", 0)).find("offset 34: 8 bits per sample"),
            std::string::npos);
  EXPECT_NE(error_of(Wav(1, 1, 16000, 16, "abcd", 400)).find("offset 40: truncated"),
            std::string::npos);
  EXPECT_NE(error_of(Wav(1, 1, 16000, 16, "abc", 3)).find("odd byte count"), std::string::npos);
  EXPECT_NE(error_of(Wav(1, 1, 16000, 16, "", 0).substr(0, 36)).find("offset 36: truncated"),
            std::string::npos);
  EXPECT_NE(error_of("RIFF").find("offset 0: starts with 'RIFF', expected a RIFF/WAVE file"),
            std::string::npos);
  EXPECT_NE(error_of("").find("offset 0: empty file"), std::string::npos);
  // 31 s declared (and present): refused from the header.
  EXPECT_NE(error_of(Wav(1, 1, 16000, 16, std::string(992000, '\0'), 992000))
                .find("offset 40: data chunk of 992000 bytes is 31.0 s of audio"),
            std::string::npos);
}

}  // namespace
}  // namespace strata::route
