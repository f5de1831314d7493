#pragma once
// The TUM cabinet keyframes (or any TUM-layout folder) as bags written by independent writers,
// made once per test process: python3-rosbag (ROS 1, raw Image and CompressedImage, lz4 chunks;
// write_rgbd_ros1.py), @mcap/core + @foxglove/rosmsg2-serialization (MCAP, zstd and lz4 chunks;
// write_rgbd_mcap.mjs) and Python's sqlite3 with the same CDR bytes (rosbag2 folder;
// write_rgbd_rosbag2.py). Files: raw.bag, compressed.bag, zstd.mcap, lz4.mcap, cabinet_rosbag2/.
// Their depth is the folder's PNG values (import with --depth-scale 5000) and their ground truth
// the TF world -> camera_rgb_optical_frame (--groundtruth-frame world).
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "tests/support/testing.h"

namespace strata::testing {

inline const std::filesystem::path& CabinetBags(const std::filesystem::path& folder) {
  static const std::filesystem::path dir = [&] {
    namespace fs = std::filesystem;
    auto quoted = [](const fs::path& p) { return "'" + p.string() + "'"; };
    const fs::path tools = SourceDir() / "tests" / "bag";
    const fs::path d = ProcessScratchDir("cabinet-bags");
    const std::string f = quoted(folder);
    const std::string py = "/usr/bin/python3 " + quoted(tools / "write_rgbd_ros1.py") + " " + f;
    const std::string node = "node " + quoted(tools / "write_rgbd_mcap.mjs") + " " + f;
    for (const std::string& command :
         {py + " " + quoted(d / "raw.bag") + " raw",
          py + " " + quoted(d / "compressed.bag") + " compressed",
          node + " " + quoted(d / "zstd.mcap") + " zstd " + quoted(d / "cdr.jsonl"),
          node + " " + quoted(d / "lz4.mcap") + " lz4",
          "/usr/bin/python3 " + quoted(tools / "write_rgbd_rosbag2.py") + " " +
              quoted(d / "cdr.jsonl") + " " + quoted(d / "cabinet_rosbag2")}) {
      const CommandResult r = RunCommand(command + " 2>&1");
      EXPECT_EQ(r.exit_code, 0) << command << "\n" << r.output;
    }
    return d;
  }();
  return dir;
}

}  // namespace strata::testing
