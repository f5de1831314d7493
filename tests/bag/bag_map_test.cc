// `make map DATA=<bag>` as a user runs it (tests/e2e/make_map.sh) on the real TurtleBot 4
// rosbag2 folder and on the 2010 laser bag without odometry, scored with strata-eval crispness:
// the median distance, in cells, from every scan end point on the optimised poses to the nearest
// occupied cell of the bundle's grid.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <map>

#include "common/file_io.h"
#include "common/manifest.h"
#include "tests/bag/rgbd_bags.h"
#include "tests/support/testing.h"

namespace strata {
namespace {
namespace fs = std::filesystem;
using testing::RunCommand;

std::string Quoted(const fs::path& p) { return "'" + p.string() + "'"; }

// Maps `relative` (under STRATA_DATA) into a fresh bundle folder; returns it.
fs::path MakeMap(const std::string& relative) {
  const fs::path out = testing::ScratchDir() / "bundle";
  const fs::path build = testing::ToolPath("import").parent_path().parent_path();
  const testing::CommandResult r =
      RunCommand("bash " + Quoted(testing::SourceDir() / "tests/e2e/make_map.sh") + " " +
                 Quoted(testing::SourceDir()) + " " + Quoted(build) + " " + Quoted(out) + " 2 " +
                 Quoted(relative) + " 2>&1");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  std::printf("%s", r.output.c_str());
  return out;
}

Json Crispness(const fs::path& bundle) {
  const testing::CommandResult r = RunCommand(
      Quoted(testing::ToolPath("eval")) + " crispness " + Quoted(bundle / "grid.yaml") + " " +
      Quoted(bundle / "trajectory.tum") + " " + Quoted(bundle / "work" / "log") + " 2>&1");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return ParseJson(r.output, "strata-eval crispness");
}

TEST(BagMap, TurtleBot4FolderMapsCrisply) {
  STRATA_DATA_OR_SKIP(folder, "rosbag/ros2/turtlebot4_macfirst_floor_take_2");
  const fs::path bundle = MakeMap("rosbag/ros2/turtlebot4_macfirst_floor_take_2");
  ASSERT_TRUE(fs::exists(bundle / "manifest.json"));
  const Json c = Crispness(bundle);
  const double median = c["median_distance_cells"].get<double>();
  std::printf("turtlebot4: crispness %.3f cells (%s points, %.1f %% on occupied cells)\n", median,
              c["points"].dump().c_str(), 100.0 * c["on_occupied_share"].get<double>());
  EXPECT_EQ(c["scans"], 357);
  EXPECT_LT(median, 1.5);
}

TEST(BagMap, LaserBagWithoutOdometryMaps) {
  STRATA_DATA_OR_SKIP(bag, "rosbag/ros1/ccny_scan_matcher_demo.bag");
  const fs::path bundle = MakeMap("rosbag/ros1/ccny_scan_matcher_demo.bag");
  ASSERT_TRUE(fs::exists(bundle / "manifest.json"));
  // The front end says it ran without an odometry prior.
  const Json match = ParseJson(ReadFileText(bundle / "work/match/manifest.json"), "match");
  EXPECT_EQ(match["front_end"]["odometry_prior"]["prior"].get<std::string>().rfind("none", 0), 0u);
  const Json c = Crispness(bundle);
  const double median = c["median_distance_cells"].get<double>();
  std::printf("ccny 2010 (no odometry): crispness %.3f cells (%s points, %.1f %% on occupied)\n",
              median, c["points"].dump().c_str(), 100.0 * c["on_occupied_share"].get<double>());
  EXPECT_EQ(c["scans"], 360);
  EXPECT_LT(median, 1.5);
}

// `make map DATA=<absolute path> IMPORT_OPTS=...` into `out` (the top Makefile, the tools of this
// build tree).
void MakeMapAt(const fs::path& data, const fs::path& out, const std::string& import_opts) {
  const fs::path build = testing::ToolPath("import").parent_path().parent_path();
  const testing::CommandResult r = RunCommand(
      "cd " + Quoted(testing::SourceDir()) +
      " && env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make --no-print-directory -j2 -o build map "
      "BUILD=" +
      Quoted(build) + " OUT=" + Quoted(out) + " DATA=" + Quoted(data) + " IMPORT_OPTS=\"" +
      import_opts + "\" 2>&1 | tail -n 30");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(out / "manifest.json")) << r.output;
}

Json Ate(const fs::path& trajectory, const fs::path& truth) {
  const testing::CommandResult r = RunCommand(Quoted(testing::ToolPath("eval")) + " ate " +
                                              Quoted(trajectory) + " " + Quoted(truth) + " 2>&1");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return ParseJson(r.output, "strata-eval ate");
}

// The cabinet keyframes as a ROS 1 bag (python3-rosbag), an MCAP file (@mcap/core, zstd) and a
// rosbag2 folder (sqlite3): each maps to the bundle of the folder itself, the same trajectory
// to the byte and so the same ATE against the motion-capture truth.
TEST(BagMap, CabinetBagsMapLikeTheFolder) {
  STRATA_DATA_OR_SKIP(folder, "tum_fr3_cabinet_kf");
  const fs::path scratch = testing::ScratchDir();
  MakeMapAt(folder, scratch / "folder", "");
  const std::string reference = ReadFileText(scratch / "folder" / "trajectory.tum");
  const Json ate = Ate(scratch / "folder" / "trajectory.tum", folder / "groundtruth.txt");
  const double rmse = ate["translation_m"]["rmse"].get<double>();
  std::printf("cabinet folder: ATE %.4f m\n", rmse);
  for (const char* bag : {"compressed.bag", "zstd.mcap", "rosbag2"}) {
    const fs::path out = scratch / bag;
    MakeMapAt(testing::CabinetBag(folder, bag), out,
              "--depth-scale 5000 --groundtruth-frame world");
    EXPECT_TRUE(ReadFileText(out / "trajectory.tum") == reference) << bag;
    const double bag_rmse =
        Ate(out / "trajectory.tum", folder / "groundtruth.txt")["translation_m"]["rmse"]
            .get<double>();
    std::printf("cabinet %s: ATE %.4f m\n", bag, bag_rmse);
    EXPECT_EQ(bag_rmse, rmse) << bag;
  }
  EXPECT_LE(rmse, 0.0139);  // the folder's own figure (stages/match/README.md: 1.38 cm)
}

// The files of a bundle (outside work/, which holds the stages' own folders) by name.
std::map<std::string, std::string> BundleFiles(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (auto it = fs::recursive_directory_iterator(dir); it != fs::recursive_directory_iterator();
       ++it) {
    if (it->is_directory() && it->path() == dir / "work") it.disable_recursion_pending();
    if (it->is_regular_file())
      files[it->path().lexically_relative(dir).generic_string()] = ReadFileText(it->path());
  }
  return files;
}

// The short simulated ward as a ROS 1 bag (python3-rosbag, raw Image), an MCAP file (@mcap/core,
// zstd) and a rosbag2 folder (sqlite3): `make map` on each gives the folder's bundle. Every
// layer and file is byte-identical; the bundle manifest is too but for its provenance (`inputs`,
// the stage manifests' SHA-256, and `stages`, which name the log's producer: strata-sim or
// strata-import); report.html and resources.json hold wall times (and the producer's name).
TEST(BagMap, WardBagsMapLikeTheFolder) {
  const fs::path& folder = testing::WardLog();
  const fs::path scratch = testing::ScratchDir();
  MakeMapAt(folder, scratch / "folder", "");
  auto reference = BundleFiles(scratch / "folder");
  ASSERT_TRUE(reference.count("markers.json"));  // the full pipeline, labels included
  EXPECT_FALSE(ParseJson(reference.at("markers.json"), "markers")["markers"].empty());
  ASSERT_TRUE(reference.count("cloud.pcd"));
  Json ref_manifest = ParseJson(reference.at("manifest.json"), "folder manifest");
  for (const char* key : {"inputs", "stages"}) ref_manifest.erase(key);
  for (const char* f : {"manifest.json", "report.html", "resources.json"}) reference.erase(f);
  for (const char* bag : {"raw.bag", "zstd.mcap", "rosbag2"}) {
    SCOPED_TRACE(bag);
    const fs::path out = scratch / bag;
    MakeMapAt(testing::WardBag(bag), out, testing::WardImportOptions());
    auto files = BundleFiles(out);
    Json manifest = ParseJson(files.at("manifest.json"), bag);
    for (const char* key : {"inputs", "stages"}) manifest.erase(key);
    EXPECT_EQ(manifest.dump(2), ref_manifest.dump(2));
    for (const char* f : {"manifest.json", "report.html", "resources.json"}) {
      EXPECT_TRUE(files.count(f)) << f;
      files.erase(f);
    }
    size_t same = 0;
    for (const auto& [name, bytes] : reference) {
      const auto it = files.find(name);
      if (it == files.end()) {
        ADD_FAILURE() << name << " is missing from the bag's bundle";
        continue;
      }
      EXPECT_TRUE(it->second == bytes) << name << " differs";
      same += it->second == bytes;
    }
    for (const auto& [name, bytes] : files) EXPECT_TRUE(reference.count(name)) << name << " extra";
    std::printf("ward %s: %zu of %zu bundle files byte-identical to the folder's\n", bag, same,
                reference.size());
  }
}

}  // namespace
}  // namespace strata
