#include "stages/changes/changes.h"

#include <gtest/gtest.h>

#include <functional>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "tests/support/testing.h"

namespace strata::changes {
namespace {
namespace fs = std::filesystem;
using testing::ErrorMessage;

constexpr double kRes = 0.05;

// The value of world cell (x, y) of a session (cells of kRes from the world origin).
using World = std::function<int8_t(int x, int y)>;

// A session's grid: the window of `width` x `height` cells from world cell (x0, y0).
grid::OccupancyGrid Window(const World& world, int x0, int y0, int width, int height) {
  grid::OccupancyGrid g;
  g.resolution_m = kRes;
  g.origin_m = Eigen::Vector2d(x0 * kRes, y0 * kRes);
  g.width = width;
  g.height = height;
  g.cells.resize(static_cast<size_t>(width) * height);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) g.at(x, y) = world(x0 + x, y0 + y);
  }
  return g;
}

bool In(int x, int y, int x0, int x1, int y0, int y1) {
  return x >= x0 && x <= x1 && y >= y0 && y <= y1;
}

// A 60 x 40 cell room (3 x 2 m) walled in, free inside. Session A: an object of 8 x 5 cells at
// x 10..17, y 10..14 (0.1 m^2), and one at x 25..29, y 28..32. Session B: the first one gone and
// a new one of 6 x 4 cells at x 40..45, y 20..23 (0.06 m^2); its east wall drawn one cell further
// in (x 58 instead of 59: within the tolerance, not a change); a single occupied cell at (35, 35)
// (noise, below the minimum area); the second object's place unknown (unknown is not free); three
// cells of value 50 (neither free nor occupied).
int8_t SessionA(int x, int y) {
  if (x == 0 || x == 59 || y == 0 || y == 39) return grid::kOccupied;
  if (In(x, y, 10, 17, 10, 14) || In(x, y, 25, 29, 28, 32)) return grid::kOccupied;
  return grid::kFree;
}
int8_t SessionB(int x, int y) {
  if (x == 0 || x == 58 || y == 0 || y == 39) return grid::kOccupied;
  if (x == 59) return y == 0 || y == 39 ? grid::kOccupied : grid::kFree;
  if (In(x, y, 40, 45, 20, 23) || (x == 35 && y == 35)) return grid::kOccupied;
  if (In(x, y, 25, 29, 28, 32)) return grid::kUnknown;
  if (In(x, y, 5, 7, 20, 20)) return 50;
  return grid::kFree;
}

Options Defaults() {
  Options o;
  o.tolerance_m = 0.1;
  o.link_m = 0.1;
  o.min_area_m2 = 0.05;
  return o;
}

const std::vector<fs::path> kNames = {"a.yaml", "b.yaml"};

TEST(Compare, HandMadeGridsGiveTheExactRegionsAndNothingElse) {
  const Comparison c =
      Compare({Window(SessionA, 0, 0, 60, 40), Window(SessionB, 0, 0, 60, 40)}, kNames, Defaults());
  const ChangeSet& set = c.set;
  EXPECT_EQ(set.geometry.width, 60);
  EXPECT_EQ(set.geometry.height, 40);
  ASSERT_EQ(set.regions.size(), 2u);
  const Region& appeared = set.regions[0];
  EXPECT_EQ(appeared.kind, Kind::kAppeared);
  EXPECT_EQ(appeared.from_session, 0);
  EXPECT_EQ(appeared.to_session, 1);
  EXPECT_EQ(appeared.runs,
            (std::vector<CellRun>{{20, 40, 46}, {21, 40, 46}, {22, 40, 46}, {23, 40, 46}}));
  EXPECT_EQ(appeared.cells, 24);
  EXPECT_NEAR(appeared.area_m2, 0.06, 1e-12);
  EXPECT_NEAR(appeared.bbox_min_m.x(), 2.0, 1e-12);
  EXPECT_NEAR(appeared.bbox_min_m.y(), 1.0, 1e-12);
  EXPECT_NEAR(appeared.bbox_max_m.x(), 2.3, 1e-12);
  EXPECT_NEAR(appeared.bbox_max_m.y(), 1.2, 1e-12);
  EXPECT_NEAR(appeared.centroid_m.x(), 2.15, 1e-12);
  EXPECT_NEAR(appeared.centroid_m.y(), 1.1, 1e-12);
  const Region& gone = set.regions[1];
  EXPECT_EQ(gone.kind, Kind::kDisappeared);
  EXPECT_EQ(gone.cells, 40);
  EXPECT_NEAR(gone.area_m2, 0.1, 1e-12);
  EXPECT_NEAR(gone.bbox_min_m.x(), 0.5, 1e-12);
  EXPECT_NEAR(gone.bbox_max_m.x(), 0.9, 1e-12);
  EXPECT_NEAR(gone.bbox_min_m.y(), 0.5, 1e-12);
  EXPECT_NEAR(gone.bbox_max_m.y(), 0.75, 1e-12);
  EXPECT_NEAR(gone.centroid_m.x(), 0.7, 1e-12);
  EXPECT_NEAR(gone.centroid_m.y(), 0.625, 1e-12);
  // Flips: the two objects (40 + 24), the shifted wall (38 inner rows x 2 cells) and the noise
  // cell; beyond the tolerance: all but the wall's; in regions: all but
  // the noise cell. Compared: every cell but the 25 unknown and the 3 of value 50 in B.
  EXPECT_EQ(set.counts.flipped, 40 + 24 + 76 + 1);
  EXPECT_EQ(set.counts.beyond_tolerance, 40 + 24 + 1);
  EXPECT_EQ(set.counts.in_regions, 40 + 24);
  EXPECT_EQ(set.counts.compared, 60 * 40 - 25 - 3);
  EXPECT_EQ(c.compared[static_cast<size_t>(30) * 60 + 27], 0);  // unknown in B
  EXPECT_EQ(c.compared[static_cast<size_t>(30) * 60 + 20], 1);
  EXPECT_EQ(set.sessions[1].occupied_cells, 2 * 60 + 2 * 38 + 24 + 1);

  // With no minimum area the noise cell is a region of its own; with no tolerance every cell of
  // the shifted wall is a change (an appeared and a disappeared line).
  Options loose = Defaults();
  loose.min_area_m2 = 0;
  EXPECT_EQ(Compare({Window(SessionA, 0, 0, 60, 40), Window(SessionB, 0, 0, 60, 40)}, kNames, loose)
                .set.regions.size(),
            3u);
  loose.tolerance_m = 0;
  loose.register_m = 0;
  loose.min_area_m2 = 0.05;
  const ChangeSet strict =
      Compare({Window(SessionA, 0, 0, 60, 40), Window(SessionB, 0, 0, 60, 40)}, kNames, loose).set;
  EXPECT_EQ(strict.regions.size(), 4u);
  EXPECT_EQ(strict.counts.beyond_tolerance, strict.counts.flipped);
}

// Session B's map off by (+2, +1) cells (a trajectory error of 0.1 m, 0.05 m): with a tolerance
// of one cell, every wall is a change unless the registration lays B on A first.
TEST(Compare, RegistrationLaysAShiftedMapOnTheEarlierOneBeforeTheTolerance) {
  auto shifted_b = [](int x, int y) { return SessionB(x - 2, y - 1); };
  Options o = Defaults();
  o.tolerance_m = 0.05;
  o.register_m = 0;
  const grid::OccupancyGrid a = Window(SessionA, 0, 0, 60, 40);
  const grid::OccupancyGrid b = Window(shifted_b, 0, 0, 63, 42);  // its walls inside
  // Unregistered: the two objects, and B's west wall two cells east of A's, as a line that
  // appeared and one that disappeared (the others differ by one cell, within the tolerance).
  const ChangeSet unregistered = Compare({a, b}, kNames, o).set;
  EXPECT_EQ(unregistered.regions.size(), 4u);
  o.register_m = 0.15;
  const ChangeSet registered = Compare({a, b}, kNames, o).set;
  ASSERT_EQ(registered.regions.size(), 2u);
  EXPECT_EQ(registered.regions[0].kind, Kind::kAppeared);
  EXPECT_EQ(registered.regions[0].cells, 24);
  EXPECT_EQ(registered.regions[0].runs[0], (CellRun{21, 42, 48}));  // where B saw it
  EXPECT_EQ(registered.regions[1].kind, Kind::kDisappeared);
  EXPECT_EQ(registered.regions[1].cells, 40);
}

TEST(Compare, GridsOfDifferentOriginsAndSizesMeetOnTheirCommonLattice) {
  const Comparison same =
      Compare({Window(SessionA, 0, 0, 60, 40), Window(SessionB, 0, 0, 60, 40)}, kNames, Defaults());
  // B shifted by (+5, -10) cells and larger (it saw more beyond the room: unknown there), A cut
  // by 2 cells on the west (its west wall unseen).
  auto wider_b = [](int x, int y) {
    return x < 0 || x > 59 || y < 0 || y > 39 ? grid::kUnknown : SessionB(x, y);
  };
  const grid::OccupancyGrid a = Window(SessionA, 2, 0, 58, 40);
  const grid::OccupancyGrid b = Window(wider_b, 5, -10, 62, 55);
  const Comparison moved = Compare({a, b}, kNames, Defaults());
  const ChangeSet& set = moved.set;
  // The union: x from world cell 2 to 67, y from -10 to 45.
  EXPECT_EQ(set.geometry.width, 65);
  EXPECT_EQ(set.geometry.height, 55);
  EXPECT_NEAR(set.geometry.origin_m.x(), 0.1, 1e-12);
  EXPECT_NEAR(set.geometry.origin_m.y(), -0.5, 1e-12);
  EXPECT_EQ(set.sessions[1].geometry.origin_m, b.origin_m);
  ASSERT_EQ(set.regions.size(), same.set.regions.size());
  for (size_t i = 0; i < set.regions.size(); ++i) {
    const Region& r = set.regions[i];
    const Region& s = same.set.regions[i];
    EXPECT_EQ(r.kind, s.kind);
    EXPECT_EQ(r.cells, s.cells);
    EXPECT_NEAR(r.area_m2, s.area_m2, 1e-12);
    EXPECT_NEAR((r.bbox_min_m - s.bbox_min_m).norm(), 0, 1e-9);
    EXPECT_NEAR((r.bbox_max_m - s.bbox_max_m).norm(), 0, 1e-9);
    EXPECT_NEAR((r.centroid_m - s.centroid_m).norm(), 0, 1e-9);
    // Runs are on the union lattice: world cell x = run x + 2, y = run y - 10.
    EXPECT_EQ(r.runs.front().x_begin + 2, s.runs.front().x_begin);
    EXPECT_EQ(r.runs.front().y - 10, s.runs.front().y);
  }
  // Cells only one of them saw are not compared.
  EXPECT_EQ(moved.compared[static_cast<size_t>(5) * 65 + 30], 0);  // y -5: only B's window
  EXPECT_EQ(moved.compared[static_cast<size_t>(30) * 65 + 1], 0);  // world x 3: not in B
  EXPECT_EQ(moved.compared[static_cast<size_t>(30) * 65 + 10], 1);

  // Grids on other lattices, or at another resolution, are refused by name.
  grid::OccupancyGrid off = b;
  off.origin_m.x() += 0.02;
  EXPECT_EQ(ErrorMessage([&] {
              Compare({a, off}, kNames, Defaults());
            }),
            "b.yaml: origin (0.27, -0.5) is not on the lattice of a.yaml (origin (0.1, 0), cells "
            "of 0.05 m): offset (3.4, -10) cells; rasterize every session on one lattice");
  grid::OccupancyGrid coarse = b;
  coarse.resolution_m = 0.1;
  EXPECT_EQ(ErrorMessage([&] {
              Compare({a, coarse}, kNames, Defaults());
            }),
            "b.yaml: resolution 0.1 m differs from a.yaml's 0.05 m; rasterize every session at "
            "one resolution");
}

TEST(Compare, ThreeSessionsCompareEachCellsConsecutiveObservations) {
  // Block P: occupied, unseen, free (disappeared from 0 to 2). Block Q: occupied, free,
  // occupied (disappeared 0 -> 1, appeared 1 -> 2).
  auto world = [](int session) {
    return [session](int x, int y) -> int8_t {
      if (In(x, y, 5, 14, 5, 9)) {
        return session == 0 ? grid::kOccupied : session == 1 ? grid::kUnknown : grid::kFree;
      }
      if (In(x, y, 25, 34, 5, 9)) return session == 1 ? grid::kFree : grid::kOccupied;
      return grid::kFree;
    };
  };
  const Comparison c = Compare({Window(world(0), 0, 0, 40, 20), Window(world(1), 0, 0, 40, 20),
                                Window(world(2), 0, 0, 40, 20)},
                               {"0.yaml", "1.yaml", "2.yaml"}, Defaults());
  ASSERT_EQ(c.set.regions.size(), 3u);
  auto describe = [](const Region& r) {
    return std::string(KindName(r.kind)) + " " + std::to_string(r.from_session) + "->" +
           std::to_string(r.to_session) + " x " + std::to_string(r.runs[0].x_begin) + " cells " +
           std::to_string(r.cells);
  };
  // Ordered by the later session, then the earlier, then kind.
  EXPECT_EQ(describe(c.set.regions[0]), "disappeared 0->1 x 25 cells 50");
  EXPECT_EQ(describe(c.set.regions[1]), "disappeared 0->2 x 5 cells 50");
  EXPECT_EQ(describe(c.set.regions[2]), "appeared 1->2 x 25 cells 50");
}

TEST(Compare, RefusesFewerThanTwoGridsAndThresholdsOutOfRange) {
  const grid::OccupancyGrid a = Window(SessionA, 0, 0, 60, 40);
  EXPECT_THROW(Compare({a}, {"a.yaml"}, Defaults()), UsageError);
  Options o = Defaults();
  o.free_max = 70;
  EXPECT_THROW(Compare({a, a}, kNames, o), UsageError);
  o = Defaults();
  o.min_area_m2 = -1;
  EXPECT_THROW(Compare({a, a}, kNames, o), UsageError);
}

// Writes a session's grid as map_server files with OpenCV's PGM writer (not ours) and a YAML
// written here.
fs::path WriteSession(const grid::OccupancyGrid& g, const fs::path& dir) {
  fs::create_directories(dir);
  cv::Mat image(g.height, g.width, CV_8UC1);
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      const int8_t v = g.at(x, y);
      image.at<uint8_t>(g.height - 1 - y, x) = v < 0 ? 205 : v >= 65 ? 0 : v <= 25 ? 254 : 205;
    }
  }
  EXPECT_TRUE(cv::imwrite((dir / "grid.pgm").string(), image));
  char origin[96];
  std::snprintf(origin, sizeof origin, "[%.3f, %.3f, 0.0]", g.origin_m.x(), g.origin_m.y());
  WriteFileAtomic(dir / "grid.yaml", std::string("image: grid.pgm\nmode: trinary\nresolution: ") +
                                         "0.05\norigin: " + origin +
                                         "\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: "
                                         "0.196\n");
  return dir;
}

TEST(ChangesTool, WritesTheLayerAndItsManifestDeterministicallyAndRefusesBadInput) {
  const fs::path dir = testing::ScratchDir();
  const fs::path a = WriteSession(Window(SessionA, 0, 0, 60, 40), dir / "a");
  const fs::path b = WriteSession(Window(SessionB, 5, -10, 55, 50), dir / "b");
  const std::string tool = testing::ShellQuoted(testing::ToolPath("changes"));
  const std::string args =
      " " + testing::ShellQuoted(a) + " " + testing::ShellQuoted(b / "grid.yaml");
  auto run = testing::RunCommand(tool + args + " --out " + testing::ShellQuoted(dir / "out1"));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  run = testing::RunCommand(tool + args + " --out " + testing::ShellQuoted(dir / "out2"));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  for (const char* f : {"changes.json", "changes.pgm", "manifest.json"}) {
    EXPECT_EQ(ReadFileBytes(dir / "out1" / f), ReadFileBytes(dir / "out2" / f)) << f;
  }
  const ChangeSet set = ReadChangesJson(dir / "out1/changes.json");
  ASSERT_EQ(set.regions.size(), 2u);
  EXPECT_EQ(set.regions[0].kind, Kind::kAppeared);
  EXPECT_NEAR(set.regions[0].area_m2, 0.06, 1e-12);
  EXPECT_EQ(set.sessions[0].grid_sha256, Sha256OfFile(a / "grid.pgm"));
  // The picture: the disappeared object (world cells x 10..17, y 10..14) grey on the union
  // lattice (origin at world cell (0, -10)), read back by OpenCV.
  const cv::Mat image = cv::imread((dir / "out1/changes.pgm").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(image.cols, 60);
  ASSERT_EQ(image.rows, 50);
  auto pixel = [&](int wx, int wy) { return image.at<uint8_t>(49 - (wy + 10), wx); };
  EXPECT_EQ(pixel(12, 12), kPixelDisappeared);
  EXPECT_EQ(pixel(42, 21), kPixelAppeared);
  EXPECT_EQ(pixel(30, 5), kPixelUnchanged);
  EXPECT_EQ(pixel(2, 5), kPixelNotCompared);  // west of B's window
  const Json manifest = ReadJsonFile(dir / "out1/manifest.json");
  EXPECT_EQ(manifest["format"], "strata.changes");
  EXPECT_EQ(manifest["inputs"].size(), 4u);
  EXPECT_EQ(manifest["metrics"]["changes"]["regions"], 2);
  EXPECT_NEAR(manifest["metrics"]["changes"]["disappeared_m2"].get<double>(), 0.1, 1e-12);

  // Bad input: a clear message, a non-zero exit and no manifest.
  const std::string out = " --out " + testing::ShellQuoted(dir / "bad");
  run = testing::RunCommand(tool + " " + testing::ShellQuoted(a) + out);
  EXPECT_EQ(run.exit_code, 2) << run.output;
  run = testing::RunCommand(tool + " " + testing::ShellQuoted(a) + " " + testing::ShellQuoted(dir) +
                            out);
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_CONTAINS(run.output, "holds no grid.yaml (expected strata-rasterize's output)");
  WriteFileAtomic(dir / "b/grid.pgm", "P5\n55 50\n255\n" + std::string(10, '\0'));
  run = testing::RunCommand(tool + args + out);
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_CONTAINS(run.output, "grid.pgm");
  EXPECT_FALSE(fs::exists(dir / "bad/manifest.json"));
}

}  // namespace
}  // namespace strata::changes
