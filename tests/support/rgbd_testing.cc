#include "tests/support/rgbd_testing.h"

#include <fstream>
#include <set>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "common/error.h"
#include "formats/log/log.h"

namespace strata::rgbd_testing {
namespace fs = std::filesystem;
namespace {

log::CameraCalibration ReadIntrinsics(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    log::CameraCalibration c;
    if (s >> c.width >> c.height >> c.fx >> c.fy >> c.cx >> c.cy >> c.depth_scale) return c;
  }
  throw ErrorInFile(file, "no 'w h fx fy cx cy depth_scale' line");
}

log::LogInfo CameraLog(const std::string& name, const log::CameraCalibration& camera,
                       bool ground_truth) {
  log::LogInfo info;
  info.name = name;
  info.source = "tum";
  info.camera = camera;
  info.has_ground_truth = ground_truth;
  return info;
}

}  // namespace

void MakeTumStyleLog(const fs::path& data, const fs::path& log_dir, const std::string& groundtruth,
                     int max_frames) {
  const log::CameraCalibration camera = ReadIntrinsics(data / "intrinsics.txt");
  fs::create_directories(log_dir);
  log::LogWriter writer(log_dir, CameraLog(data.filename().string(), camera, !groundtruth.empty()));
  std::ifstream in(data / "associations.txt");
  if (!in) throw ErrorInFile(data / "associations.txt", "cannot open");
  std::string line;
  std::set<std::string> linked;
  int count = 0;
  while (std::getline(in, line) && (max_frames < 0 || count < max_frames)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    double t_rgb, t_depth;
    std::string rgb, depth;
    if (!(s >> t_rgb >> rgb >> t_depth >> depth)) throw ErrorInFile(data, "bad association line");
    for (const std::string& p : {rgb, depth}) {
      const std::string top = fs::path(p).begin()->string();
      if (linked.insert(top).second && !fs::exists(log_dir / top)) {
        fs::create_directory_symlink(fs::absolute(data / top), log_dir / top);
      }
    }
    writer.AddRgbdFrameFiles({t_rgb, rgb, depth});
    ++count;
  }
  if (!groundtruth.empty()) writer.SetGroundTruthFile(data / groundtruth);
  writer.SetProvenance("rgbd_testing", nlohmann::ordered_json::object());
  writer.Finish();
}

void MakeImageLog(const std::vector<ImageFrame>& frames, const fs::path& intrinsics_file,
                  const fs::path& log_dir) {
  const log::CameraCalibration camera = ReadIntrinsics(intrinsics_file);
  fs::create_directories(log_dir);
  log::LogWriter writer(log_dir, CameraLog("images", camera, false));
  double stamp = 1.0;
  for (const ImageFrame& f : frames) {
    const cv::Mat color = cv::imread(f.color.string(), cv::IMREAD_COLOR);
    if (color.empty()) throw ErrorInFile(f.color, "cannot decode");
    cv::Mat depth = cv::Mat::zeros(color.rows, color.cols, CV_16UC1);
    if (f.depth) {
      depth = cv::imread(f.depth->string(), cv::IMREAD_UNCHANGED);
      if (depth.type() != CV_16UC1) throw ErrorInFile(*f.depth, "not a 16-bit depth image");
    }
    writer.AddRgbdFrame(stamp, color, depth);
    stamp += 1.0;
  }
  writer.SetProvenance("rgbd_testing", nlohmann::ordered_json::object());
  writer.Finish();
}

}  // namespace strata::rgbd_testing
