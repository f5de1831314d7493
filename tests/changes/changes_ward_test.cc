// Issue 17, acceptance 6: the simulated ward with furniture moved between two sessions. The
// change layer must find every moved item's old and new footprint, and nothing else above
// 0.1 m^2.
//
// Session A: the e2e suite's ward bundle (`make map`, examples/ward.json, seed 1). Session B: the
// same route with another seed (2) after examples/moves/ward_rearranged.json, added to A's bundle
// by `make map BASE=` (fixture make_changes.sh). Two cases:
//  - each session rasterised on its own optimised graph (B's: its front end's optimize in the
//    bundle's sessions/1/work), compared by strata-changes: both start at the same pose, the
//    first pose being the map origin of each, so their grids share one frame;
//  - through `make map` itself: the bundle's change layer (the sessions aligned by strata-align,
//    optimised jointly, each rasterised alone on its joint trajectory).
// Which items moved and where is read from the two sessions' truth (truth/world.json), not from
// this file.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "common/file_io.h"
#include "common/manifest.h"
#include "formats/changes/changes.h"
#include "tests/support/testing.h"

namespace strata::changes {
namespace {
namespace fs = std::filesystem;
using testing::RunCommand;
using testing::ShellQuoted;

// The bars of the test: a footprint is the item's rectangle grown by kMarginM (the change
// layer's tolerance, 0.1 m, and the maps' few centimetres of error); a region is the footprint's
// when at least kInsideFraction of its cells lie in it; it finds the footprint when it also
// spans at least kSpanFraction of the footprint's longer side.
constexpr double kMarginM = 0.15;
constexpr double kInsideFraction = 0.8;
constexpr double kSpanFraction = 0.5;
constexpr double kOtherAreaMaxM2 = 0.1;  // the figure

struct Footprint {
  std::string name;
  Kind kind;  // its old place disappears, its new one appears
  Eigen::Vector2d center;
  Eigen::Vector2d size;
  double yaw_rad;
  // The point in the footprint's own axes.
  Eigen::Vector2d Local(const Eigen::Vector2d& world) const {
    return Eigen::Rotation2Dd(-yaw_rad) * (world - center);
  }
  bool Contains(const Eigen::Vector2d& world, double margin) const {
    const Eigen::Vector2d l = Local(world).cwiseAbs();
    return l.x() <= size.x() / 2 + margin && l.y() <= size.y() / 2 + margin;
  }
};

Footprint FootprintOf(const Json& item, Kind kind) {
  return {item["name"].get<std::string>(), kind,
          Eigen::Vector2d(item["center"][0].get<double>(), item["center"][1].get<double>()),
          Eigen::Vector2d(item["size_m"][0].get<double>(), item["size_m"][1].get<double>()),
          item.value("yaw_deg", 0.0) * M_PI / 180};
}

// The old and new footprints of every piece of furniture and object whose place differs
// between the two worlds as simulated.
std::vector<Footprint> MovedFootprints(const Json& a, const Json& b) {
  std::vector<Footprint> out;
  for (const char* key : {"furniture", "objects"}) {
    if (!a.contains(key)) continue;
    for (size_t i = 0; i < a[key].size(); ++i) {
      const Json& before = a[key][i];
      const Json& after = b[key][i];
      if (before["center"] == after["center"] &&
          before.value("yaw_deg", 0.0) == after.value("yaw_deg", 0.0)) {
        continue;
      }
      out.push_back(FootprintOf(before, Kind::kDisappeared));
      out.push_back(FootprintOf(after, Kind::kAppeared));
    }
  }
  return out;
}

// world_from_map: the true first pose (the map origin of both sessions).
Eigen::Isometry2d FirstPose(const fs::path& groundtruth) {
  const std::string text = ReadFileText(groundtruth);
  size_t at = 0;
  while (text[at] == '#') at = text.find('\n', at) + 1;
  double t, x, y, z, qx, qy, qz, qw;
  EXPECT_EQ(std::sscanf(text.c_str() + at, "%lf %lf %lf %lf %lf %lf %lf %lf", &t, &x, &y, &z, &qx,
                        &qy, &qz, &qw),
            8);
  Eigen::Isometry2d pose = Eigen::Isometry2d::Identity();
  pose.linear() = Eigen::Rotation2Dd(2 * std::atan2(qz, qw)).toRotationMatrix();
  pose.translation() = Eigen::Vector2d(x, y);
  return pose;
}

void RunOrFail(const std::string& command) {
  const auto result = RunCommand(command);
  ASSERT_EQ(result.exit_code, 0) << command << "\n" << result.output;
}

const fs::path kWard(STRATA_WARD_BUNDLE "/work");
const fs::path kRoot(STRATA_CHANGES_ROOT);

// Scores a change layer against the moved items: every old and new footprint found, and the
// largest region that is none of them no larger than the figure. `world_from_map` is the
// map frame in the world's.
void ExpectEveryMoveAndNothingElse(const ChangeSet& set, const Eigen::Isometry2d& world_from_map) {
  const Json world_a = ReadJsonFile(kWard / "log/truth/world.json");
  const Json world_b = ReadJsonFile(kRoot / "log-b/truth/world.json");
  const std::vector<Footprint> moved = MovedFootprints(world_a, world_b);
  ASSERT_EQ(moved.size(), 6u) << "examples/moves/ward_rearranged.json moves three pieces";
  const grid::GridGeometry& g = set.geometry;
  std::vector<int> found(moved.size(), 0);
  double other_area_max = 0;
  std::cout << "compared " << set.counts.compared << " cells, flipped " << set.counts.flipped
            << ", beyond tolerance " << set.counts.beyond_tolerance << ", in regions "
            << set.counts.in_regions << "; " << set.regions.size() << " regions\n";
  for (size_t k = 0; k < set.regions.size(); ++k) {
    const Region& r = set.regions[k];
    std::vector<Eigen::Vector2d> cells;  // world frame
    for (const CellRun& run : r.runs) {
      for (int x = run.x_begin; x < run.x_end; ++x) {
        cells.push_back(world_from_map *
                        (g.origin_m + g.resolution_m * Eigen::Vector2d(x + 0.5, run.y + 0.5)));
      }
    }
    // The footprint of its kind holding most of its cells.
    int best = -1;
    size_t best_inside = 0;
    for (size_t f = 0; f < moved.size(); ++f) {
      if (moved[f].kind != r.kind) continue;
      size_t inside = 0;
      for (const Eigen::Vector2d& c : cells) inside += moved[f].Contains(c, kMarginM);
      if (inside > best_inside) best = static_cast<int>(f), best_inside = inside;
    }
    const double fraction = static_cast<double>(best_inside) / cells.size();
    std::printf("region %zu %s %.3f m^2 centroid (%.2f, %.2f) map:", k + 1, KindName(r.kind),
                r.area_m2, r.centroid_m.x(), r.centroid_m.y());
    if (best >= 0 && fraction >= kInsideFraction) {
      // Its span along the footprint's longer side.
      const Footprint& f = moved[best];
      const int axis = f.size.x() >= f.size.y() ? 0 : 1;
      double lo = 1e9, hi = -1e9;
      for (const Eigen::Vector2d& c : cells) {
        if (!f.Contains(c, kMarginM)) continue;
        lo = std::min(lo, f.Local(c)[axis]);
        hi = std::max(hi, f.Local(c)[axis]);
      }
      const double span = hi - lo + g.resolution_m;
      std::printf(" %.0f %% in the %s place of %s, spanning %.2f of its %.2f m\n", 100 * fraction,
                  r.kind == Kind::kDisappeared ? "old" : "new", f.name.c_str(), span, f.size[axis]);
      if (span >= kSpanFraction * f.size[axis]) ++found[best];
    } else {
      std::printf(" no moved item's (best %.0f %%)\n", 100 * fraction);
      other_area_max = std::max(other_area_max, r.area_m2);
    }
  }
  for (size_t f = 0; f < moved.size(); ++f) {
    EXPECT_GE(found[f], 1) << (moved[f].kind == Kind::kDisappeared ? "old" : "new")
                           << " footprint of " << moved[f].name << " not found";
  }
  std::cout << "largest region that is no moved item's: " << other_area_max << " m^2\n";
  EXPECT_LE(other_area_max, kOtherAreaMaxM2);
}

// The sessions' true first pose, the same in both (one route): each one's map origin.
Eigen::Isometry2d SharedStart() {
  const Eigen::Isometry2d a = FirstPose(kWard / "log/groundtruth.tum");
  const Eigen::Isometry2d b = FirstPose(kRoot / "log-b/groundtruth.tum");
  EXPECT_LT((a.matrix() - b.matrix()).norm(), 1e-9) << "not one start pose";
  return a;
}

TEST(ChangeLayer, WardOnEachSessionsOwnGraphFindsEveryOldAndNewFootprintAndNothingElse) {
  ASSERT_TRUE(fs::exists(kWard / "rasterize/manifest.json")) << kWard << ": fixture e2e_ward";
  const fs::path b_graph = kRoot / "bundle/sessions/1/work/optimize";
  ASSERT_TRUE(fs::exists(b_graph / "manifest.json")) << b_graph << ": fixture changes_bundle";
  const fs::path bin = testing::ToolPath("changes").parent_path();
  const fs::path dir = testing::ScratchDir();
  RunOrFail(ShellQuoted(bin / "strata-rasterize") + " " + ShellQuoted(b_graph) + " " +
            ShellQuoted(kRoot / "log-b") + " --out " + ShellQuoted(dir / "b"));
  RunOrFail(ShellQuoted(bin / "strata-changes") + " " + ShellQuoted(kWard / "rasterize") + " " +
            ShellQuoted(dir / "b") + " --out " + ShellQuoted(dir / "changes"));
  ExpectEveryMoveAndNothingElse(ReadChangesJson(dir / "changes/changes.json"), SharedStart());
}

TEST(ChangeLayer, WardThroughMakeMapFindsEveryOldAndNewFootprintAndNothingElse) {
  const fs::path bundle = kRoot / "bundle";
  ASSERT_TRUE(fs::exists(bundle / "manifest.json")) << bundle << ": fixture changes_bundle";
  const Json manifest = ReadJsonFile(bundle / "manifest.json");
  std::vector<std::string> files;
  for (const Json& layer : manifest["layers"]) files.push_back(layer["file"]);
  ASSERT_NE(std::find(files.begin(), files.end(), "changes.json"), files.end());
  EXPECT_NE(std::find(files.begin(), files.end(), "changes.pgm"), files.end());
  // Both sessions aligned (the map frame is session 0's, whose first pose is its origin).
  ASSERT_EQ(manifest["sessions"].size(), 2u);
  const ChangeSet set = ReadChangesJson(bundle / "changes.json");
  ASSERT_EQ(set.sessions.size(), 2u);
  ExpectEveryMoveAndNothingElse(set, FirstPose(kWard / "log/groundtruth.tum"));
  // The layer's node in the scene (one child per region) and its section in the report.
  const std::string glb = ReadFileText(bundle / "map.glb");
  const uint32_t json_length = static_cast<uint8_t>(glb[12]) | static_cast<uint8_t>(glb[13]) << 8 |
                               static_cast<uint8_t>(glb[14]) << 16;
  size_t children = 0;
  const Json gltf = Json::parse(glb.substr(20, json_length));
  for (const Json& node : gltf["nodes"]) {
    if (node["name"] == "changes") children = node["children"].size();
  }
  EXPECT_EQ(children, set.regions.size());
  EXPECT_CONTAINS(ReadFileText(bundle / "report.html"), "<h2>Changes between sessions</h2>");
}

}  // namespace
}  // namespace strata::changes
