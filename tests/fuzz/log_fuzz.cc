// Fuzz target: the Strata log reader (formats/log) on a folder whose one file is the input.
// Selector: 0 manifest.json, 1 odometry.txt, 2 rgbd.txt, 3 scans.bin, 4 groundtruth.tum. The
// other files come from a small valid log; for a stream file the manifest's SHA-256 is updated
// so the input reaches the stream's parser rather than stopping at the digest check.
#include <cmath>
#include <limits>
#include <map>

#include <opencv2/core.hpp>

#include "common/file_io.h"
#include "common/manifest.h"
#include "formats/log/log.h"
#include "tests/fuzz/fuzz_support.h"

namespace strata::fuzz {
namespace fs = std::filesystem;
namespace {

constexpr const char* kFiles[] = {"manifest.json", "odometry.txt", "rgbd.txt", "scans.bin",
                                  "groundtruth.tum"};
constexpr const char* kRoles[] = {"", "odometry", "rgbd_index", "scans", "groundtruth"};

// The files of a small valid log, by path relative to its folder.
const std::map<std::string, std::string>& BaseLog() {
  static const std::map<std::string, std::string> files = [] {
    const fs::path dir = ScratchFolder() / "base-log";
    ResetFolder(dir);
    log::LogInfo info;
    info.name = "fuzz";
    info.source = "test";
    log::LaserCalibration laser;
    laser.beam_count = 3;
    laser.angle_min_rad = -0.5;
    laser.angle_increment_rad = 0.5;
    laser.range_min_m = 0.05;
    laser.range_max_m = 20.0;
    info.laser = laser;
    log::CameraCalibration camera;
    camera.width = 2;
    camera.height = 2;
    camera.fx = camera.fy = 500.0;
    camera.cx = camera.cy = 0.5;
    info.camera = camera;
    log::LogWriter w(dir, info);
    w.AddOdometry({1.0, {0.0, 0.0, 0.0}});
    w.AddOdometry({1.1, {0.1, 0.0, 0.05}});
    w.AddScan({1.05, {1.0f, std::numeric_limits<float>::infinity(), 2.5f}});
    w.AddScan({1.15, {1.5f, 1.25f, 3.0f}});
    w.AddRgbdFrame(1.07, cv::Mat(2, 2, CV_8UC3, cv::Scalar(1, 2, 3)),
                   cv::Mat(2, 2, CV_16UC1, cv::Scalar(1000)));
    const fs::path gt = ScratchFolder() / "gt.tum";
    WriteBytes(gt, "# strata.trajectory 1\n1.000000 0 0 0 0 0 0 1\n1.100000 0.1 0 0 0 0 0 1\n");
    w.SetGroundTruthFile(gt);
    w.SetProvenance("strata-fuzz", Json::object());
    w.Finish();
    std::map<std::string, std::string> out;
    for (const auto& entry : fs::recursive_directory_iterator(dir)) {
      if (!entry.is_regular_file()) continue;
      out[entry.path().lexically_relative(dir).generic_string()] = ReadFileText(entry.path());
    }
    return out;
  }();
  return files;
}

void ReadEverything(const fs::path& dir) {
  log::LogReader reader(dir);
  reader.ReadOdometry();
  reader.ReadScans();
  const std::vector<log::RgbdFrame> frames = reader.ReadRgbdIndex();
  for (size_t i = 0; i < frames.size() && i < 4; ++i) {
    reader.LoadColor(frames[i]);
    reader.LoadDepth(frames[i]);
  }
  reader.ReadGroundTruth();
}

}  // namespace

std::vector<Seed> Seeds() {
  std::vector<Seed> seeds;
  for (uint8_t i = 0; i < 5; ++i) {
    seeds.push_back({std::string("seed-") + kFiles[i], WithSelector(i, BaseLog().at(kFiles[i]))});
  }
  return seeds;
}

}  // namespace strata::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace strata::fuzz;
  const Selected in = Select(data, size, 5);
  const std::filesystem::path dir = ScratchFolder() / "log";
  ResetFolder(dir);
  std::string manifest_text;
  for (const auto& [path, bytes] : BaseLog()) {
    if (path == "manifest.json") {
      manifest_text = bytes;
    } else {
      WriteBytes(dir / path, bytes);
    }
  }
  if (in.selector == 0) {
    manifest_text = std::string(in.rest);
  } else {
    WriteBytes(dir / kFiles[in.selector], in.rest);
    strata::Json manifest = strata::Json::parse(manifest_text);
    for (auto& f : manifest["files"]) {
      if (f["role"] == kRoles[in.selector]) f["sha256"] = strata::Sha256Hex(in.rest);
    }
    manifest_text = manifest.dump(2);
  }
  WriteBytes(dir / "manifest.json", manifest_text);
  Guard([&] { ReadEverything(dir); });
  return 0;
}
