#pragma once
// RGB-D recordings as bags written by independent writers, each made once per test process:
// python3-rosbag (ROS 1, raw Image and CompressedImage, lz4 chunks; write_rgbd_ros1.py),
// @mcap/core + @foxglove/rosmsg2-serialization (MCAP, zstd and lz4 chunks; write_rgbd_mcap.mjs)
// and Python's sqlite3 with the same CDR bytes (rosbag2 folder; write_rgbd_rosbag2.py). Files:
// raw.bag, compressed.bag, zstd.mcap, lz4.mcap, rosbag2/, twin16.bag and twin32.bag (16UC1
// millimetres and its 32FC1 metres twin).
//  - CabinetBag: the TUM cabinet keyframes. Their depth is the folder's PNG values (import with
//    --depth-scale 5000) and their ground truth the TF world -> camera_rgb_optical_frame
//    (--groundtruth-frame world).
//  - WardLog / WardBag: a short simulated ward log (laser, odometry, RGB-D, ground truth; a route
//    past two objects of its database) as a
//    ROS recording carries it (strata_log.py ros: stamps on whole nanoseconds, the LaserScan
//    fields in float32), and its bags (LaserScan, Odometry, /tf_static mounts, /tf map ->
//    base_link ground truth: --groundtruth-frame map).
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <string>

#include "common/manifest.h"
#include "tests/support/testing.h"

namespace strata::testing {

// The bag `bag` (one of the files above) of `folder`, written into `dir` when it is not there yet:
// each test process writes only the bags it uses (rosbag2/ needs zstd.mcap's CDR dump first).
inline std::filesystem::path RgbdBag(const std::filesystem::path& folder,
                                     const std::filesystem::path& dir, const std::string& bag) {
  namespace fs = std::filesystem;
  const fs::path out = dir / bag;
  if (fs::exists(out)) return out;
  const fs::path tools = SourceDir() / "tests" / "bag";
  const std::string py = "/usr/bin/python3 " + ShellQuoted(tools / "write_rgbd_ros1.py") + " " +
                         ShellQuoted(folder) + " " + ShellQuoted(out) + " ";
  const std::string node = "node " + ShellQuoted(tools / "write_rgbd_mcap.mjs") + " " +
                           ShellQuoted(folder) + " " + ShellQuoted(out) + " ";
  std::string command;
  if (bag == "rosbag2") {
    RgbdBag(folder, dir, "zstd.mcap");
    command = "/usr/bin/python3 " + ShellQuoted(tools / "write_rgbd_rosbag2.py") + " " +
              ShellQuoted(dir / "cdr.jsonl") + " " + ShellQuoted(out);
  } else if (bag == "zstd.mcap") {
    command = node + "zstd " + ShellQuoted(dir / "cdr.jsonl");
  } else if (bag == "lz4.mcap") {
    command = node + "lz4";
  } else {
    command = py + out.stem().string();  // raw, compressed, twin16, twin32
  }
  const CommandResult r = RunCommand(command + " 2>&1");
  EXPECT_EQ(r.exit_code, 0) << command << "\n" << r.output;
  return out;
}

inline std::filesystem::path CabinetBag(const std::filesystem::path& folder,
                                        const std::string& bag) {
  static const std::filesystem::path dir = ProcessScratchDir("cabinet-bags");
  return RgbdBag(folder, dir, bag);
}

// Seconds of the simulated ward route (tests/bag/ward_route.json, in Ward 1 with two objects in
// view): laser, odometry, 35 RGB-D frames and markers, short enough for four `make map` runs.
inline constexpr double kWardSeconds = 7.0;

inline const std::filesystem::path& WardLog() {
  static const std::filesystem::path dir = [] {
    const std::filesystem::path d = ProcessScratchDir("ward-log");
    const std::string sim = ShellQuoted(ToolPath("sim")) + " " +
                            ShellQuoted(SourceDir() / "examples/ward.json") + " --route " +
                            ShellQuoted(SourceDir() / "tests/bag/ward_route.json") +
                            " --seed 1 --max-duration " + std::to_string(kWardSeconds) + " --out " +
                            ShellQuoted(d / "sim") + " 2>&1";
    CommandResult r = RunCommand(sim);
    EXPECT_EQ(r.exit_code, 0) << sim << "\n" << r.output;
    const std::string ros = "/usr/bin/python3 " +
                            ShellQuoted(SourceDir() / "tests/bag/strata_log.py") + " ros " +
                            ShellQuoted(d / "sim") + " " + ShellQuoted(d / "ward") + " 2>&1";
    r = RunCommand(ros);
    EXPECT_EQ(r.exit_code, 0) << ros << "\n" << r.output;
    return d / "ward";
  }();
  return dir;
}

inline std::filesystem::path WardBag(const std::string& bag) {
  static const std::filesystem::path dir = ProcessScratchDir("ward-bags");
  return RgbdBag(WardLog(), dir, bag);
}

// The import options the ward bags need to give the folder's log: the ground truth's TF frame,
// the folder's depth limit (a CameraInfo has none) and the object database the simulator wrote
// beside its log (a bag holds none). Scratch paths hold no spaces: no quoting inside IMPORT_OPTS.
inline std::string WardImportOptions() {
  const Json m = ReadJsonFile(WardLog() / "manifest.json");
  return "--groundtruth-frame map --depth-max " + m["calibration"]["camera"]["depth_max_m"].dump() +
         " --object-database " + (WardLog() / m["object_database"].get<std::string>()).string();
}

}  // namespace strata::testing
