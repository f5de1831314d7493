#pragma once
// RGB-D recordings as bags written by independent writers, made once per test process:
// python3-rosbag (ROS 1, raw Image and CompressedImage, lz4 chunks; write_rgbd_ros1.py),
// @mcap/core + @foxglove/rosmsg2-serialization (MCAP, zstd and lz4 chunks; write_rgbd_mcap.mjs)
// and Python's sqlite3 with the same CDR bytes (rosbag2 folder; write_rgbd_rosbag2.py). Files:
// raw.bag, compressed.bag, zstd.mcap, lz4.mcap, rosbag2/, and with `twins` twin16.bag and
// twin32.bag (16UC1 millimetres and its 32FC1 metres twin).
//  - CabinetBags: the TUM cabinet keyframes. Their depth is the folder's PNG values (import with
//    --depth-scale 5000) and their ground truth the TF world -> camera_rgb_optical_frame
//    (--groundtruth-frame world).
//  - WardLog / WardBags: a short simulated ward log (laser, odometry, RGB-D, ground truth; a route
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

inline std::filesystem::path WriteRgbdBags(const std::filesystem::path& folder,
                                           const std::string& name, bool twins) {
  namespace fs = std::filesystem;
  const fs::path tools = SourceDir() / "tests" / "bag";
  const fs::path d = ProcessScratchDir(name + "-bags");
  const std::string f = ShellQuoted(folder);
  const std::string py = "/usr/bin/python3 " + ShellQuoted(tools / "write_rgbd_ros1.py") + " " + f;
  const std::string node = "node " + ShellQuoted(tools / "write_rgbd_mcap.mjs") + " " + f;
  std::vector<std::string> commands = {
      py + " " + ShellQuoted(d / "raw.bag") + " raw",
      py + " " + ShellQuoted(d / "compressed.bag") + " compressed",
      node + " " + ShellQuoted(d / "zstd.mcap") + " zstd " + ShellQuoted(d / "cdr.jsonl"),
      node + " " + ShellQuoted(d / "lz4.mcap") + " lz4",
      "/usr/bin/python3 " + ShellQuoted(tools / "write_rgbd_rosbag2.py") + " " +
          ShellQuoted(d / "cdr.jsonl") + " " + ShellQuoted(d / "rosbag2")};
  if (twins) {
    commands.push_back(py + " " + ShellQuoted(d / "twin16.bag") + " twin16");
    commands.push_back(py + " " + ShellQuoted(d / "twin32.bag") + " twin32");
  }
  for (const std::string& command : commands) {
    const CommandResult r = RunCommand(command + " 2>&1");
    EXPECT_EQ(r.exit_code, 0) << command << "\n" << r.output;
  }
  return d;
}

inline const std::filesystem::path& CabinetBags(const std::filesystem::path& folder) {
  static const std::filesystem::path dir = WriteRgbdBags(folder, "cabinet", false);
  return dir;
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

inline const std::filesystem::path& WardBags() {
  static const std::filesystem::path dir = WriteRgbdBags(WardLog(), "ward", true);
  return dir;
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
