#include "stages/extract/extract.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <set>
#include <tuple>

#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "formats/features/features.h"
#include "formats/trajectory/tum.h"
#include "tests/support/rgbd_testing.h"
#include "tests/support/testing.h"

namespace strata::extract {
namespace {
namespace fs = std::filesystem;

const features::Intrinsics kTum{640, 480, 535.4, 539.2, 320.1, 247.6};

TEST(BackProject, UsesPixelThenNeighbourhood) {
  cv::Mat depth = cv::Mat::zeros(480, 640, CV_16UC1);
  depth.at<uint16_t>(100, 200) = 10000;  // 2 m at 5000 / m
  depth.at<uint16_t>(301, 401) = 7500;   // 1.5 m, a neighbour of (400, 300)
  depth.at<uint16_t>(50, 50) = 30000;    // 6 m: beyond the limit
  Eigen::Vector3f p;
  ASSERT_TRUE(BackProject(depth, 200.2f, 99.8f, kTum, 5000.0, 0.3, 4.0, &p));
  EXPECT_FLOAT_EQ(p.z(), 2.0f);
  EXPECT_NEAR(p.x(), (200.2 - 320.1) * 2.0 / 535.4, 1e-6);
  EXPECT_NEAR(p.y(), (99.8 - 247.6) * 2.0 / 539.2, 1e-6);
  ASSERT_TRUE(BackProject(depth, 400.0f, 300.0f, kTum, 5000.0, 0.3, 4.0, &p));
  EXPECT_FLOAT_EQ(p.z(), 1.5f);
  EXPECT_FALSE(BackProject(depth, 50.0f, 50.0f, kTum, 5000.0, 0.3, 4.0, &p));
  EXPECT_FALSE(BackProject(depth, 10.0f, 10.0f, kTum, 5000.0, 0.3, 4.0, &p));
  EXPECT_FALSE(BackProject(depth, -3.0f, 10.0f, kTum, 5000.0, 0.3, 4.0, &p));
}

TEST(ExtractFrame, RealCabinetFrame) {
  STRATA_DATA_OR_SKIP(data, "tum_fr3_cabinet_kf");
  const cv::Mat color = cv::imread((data / "rgb/0005_rgb_raw.jpg").string(), cv::IMREAD_COLOR);
  const cv::Mat depth =
      cv::imread((data / "depth/0005_depth_raw.png").string(), cv::IMREAD_UNCHANGED);
  Options options;
  const FrameResult r = ExtractFrame(color, depth, kTum, 5000.0, options);
  const auto& k = r.keyframe;
  ASSERT_GE(k.keypoints.size(), 100u);
  EXPECT_LE(k.keypoints.size(), static_cast<size_t>(options.orb_features));
  size_t valid = 0;
  for (size_t i = 0; i < k.keypoints.size(); ++i) {
    if (!k.valid[i]) continue;
    ++valid;
    const Eigen::Vector3f& p = k.points[i];
    EXPECT_GE(p.z(), 0.3f);
    EXPECT_LE(p.z(), 4.0f);
    // The point projects back within a pixel and a half of its keypoint (3×3 fallback).
    const double u = kTum.fx * p.x() / p.z() + kTum.cx, v = kTum.fy * p.y() / p.z() + kTum.cy;
    EXPECT_LT(std::hypot(u - k.keypoints[i].x, v - k.keypoints[i].y), 1.5);
  }
  EXPECT_GT(valid, k.keypoints.size() * 7 / 10);
  // The cloud: one point per voxel, all within the depth limits.
  ASSERT_GT(r.cloud.points.size(), 2000u);
  std::set<std::tuple<int, int, int>> voxels;
  for (const auto& p : r.cloud.points) {
    EXPECT_GE(p.z(), 0.29f);
    EXPECT_LE(p.z(), 4.01f);
    voxels.insert({int(std::floor(p.x() / 0.02)), int(std::floor(p.y() / 0.02)),
                   int(std::floor(p.z() / 0.02))});
  }
  EXPECT_EQ(voxels.size(), r.cloud.points.size());
  // Deterministic.
  const FrameResult again = ExtractFrame(color, depth, kTum, 5000.0, options);
  EXPECT_EQ(features::EncodeFeatures({kTum, {again.keyframe}}),
            features::EncodeFeatures({kTum, {k}}));
}

TEST(ExtractRun, CabinetLogIsDeterministicAcrossThreads) {
  STRATA_DATA_OR_SKIP(data, "tum_fr3_cabinet_kf");
  const fs::path dir = testing::ScratchDir();
  rgbd_testing::MakeTumStyleLog(data, dir / "log", "groundtruth.txt", 10);
  Options options;
  options.log = dir / "log";
  options.progress = false;
  options.threads = 1;
  options.out = dir / "one";
  const Summary s = extract::Run(options);
  EXPECT_EQ(s.frames, 10);
  EXPECT_EQ(s.keyframes, 10);
  EXPECT_GT(s.mean_valid_keypoints, 100.0);
  options.threads = 2;
  options.out = dir / "two";
  extract::Run(options);
  for (const char* f : {"features.feat", "manifest.json", "clouds/000009.ncl"}) {
    EXPECT_EQ(ReadFileBytes(dir / "one" / f), ReadFileBytes(dir / "two" / f)) << f;
  }
  const auto file = features::ReadFeatures(dir / "one/features.feat");
  ASSERT_EQ(file.keyframes.size(), 10u);
  EXPECT_EQ(file.keyframes[9].node_id, 9);
  EXPECT_NEAR(file.keyframes[9].stamp, 1341841284.9067, 1e-6);
  const Manifest m = ReadManifest(dir / "one", features::kManifestFormat, {1});
  EXPECT_EQ(m.files.size(), 11u);
  // features.feat is written as keyframes finish (in node order, through a bounded reorder
  // window at 2 threads); the counts accumulated on the way match the file.
  size_t total = 0, valid = 0;
  for (const auto& k : file.keyframes) {
    total += k.keypoints.size();
    for (uint8_t v : k.valid) valid += v;
  }
  EXPECT_EQ(m.extra.at("keypoints").get<size_t>(), total);
  EXPECT_EQ(m.extra.at("valid_keypoints").get<size_t>(), valid);
  EXPECT_DOUBLE_EQ(s.mean_keypoints, static_cast<double>(total) / 10);
  EXPECT_DOUBLE_EQ(s.mean_valid_keypoints, static_cast<double>(valid) / 10);
  // Every-2nd-frame selection.
  options.every_n = 2;
  options.out = dir / "half";
  EXPECT_EQ(extract::Run(options).keyframes, 5);
}

// An RGB-D-only log gets a z-up map frame on the floor of keyframe 0. Checked against the
// motion-capture frame of the cabinet ground truth (z up): the detected floor normal, moved by
// the true pose of camera 0, is within 10 degrees of the truth's z.
TEST(ExtractRun, CabinetMapFrameIsZUpOnTheFloor) {
  STRATA_DATA_OR_SKIP(data, "tum_fr3_cabinet_kf");
  const fs::path dir = testing::ScratchDir();
  rgbd_testing::MakeTumStyleLog(data, dir / "log", "groundtruth.txt", 1);
  Options options;
  options.log = dir / "log";
  options.progress = false;
  options.out = dir / "out";
  extract::Run(options);
  Manifest m = ReadManifest(dir / "out", features::kManifestFormat, {1});
  const std::string frame = m.extra.at("map_frame");
  std::printf("map frame: %s\n", frame.c_str());
  EXPECT_NE(frame.find("z up, floor at z = 0"), std::string::npos) << frame;
  Manifest view;
  view.extra["base_from_camera"] = m.extra.at("map_from_first_base");
  const Eigen::Isometry3d map_from_camera = features::BaseFromCamera(view, dir / "out");
  // The floor normal in camera 0's frame is the map's z axis seen from the camera.
  const Eigen::Vector3d up_in_camera = map_from_camera.linear().row(2).transpose();
  const auto truth = trajectory::ReadTum(data / "groundtruth.txt");
  const Eigen::Vector3d up_in_truth = truth.at(0).pose.linear() * up_in_camera;
  const double tilt_deg = std::acos(std::min(1.0, up_in_truth.z())) * 180.0 / M_PI;
  std::printf("floor normal vs the truth's z: %.2f deg; camera height %.3f m\n", tilt_deg,
              map_from_camera.translation().z());
  // The floor, not the cabinet top 0.53 m below the camera nor a slanted strip of its side
  // (what a 34° cone around the camera's up found, 8.8° off the truth: this camera looks 42.6°
  // down). Measured 1.95° (frame 0's mocap pose is the least consistent of the set) and 1.089 m
  // against the truth's 1.102 m camera height over its z = 0 (the mocap floor).
  EXPECT_LT(tilt_deg, 3.0);
  EXPECT_NEAR(map_from_camera.translation().z(), truth.at(0).pose.translation().z(), 0.03);
  EXPECT_NE(frame.find("plane of 9940 points"), std::string::npos) << frame;
  // A floor point of the first cloud lands at z = 0 in the map: its points reach down to it.
  const auto cloud = features::ReadNodeCloud(dir / "out" / features::NodeCloudPath(0));
  size_t near_floor = 0;
  for (const auto& p : cloud.points)
    near_floor += std::abs((map_from_camera * p.cast<double>()).z()) < 0.02;
  EXPECT_GT(near_floor, 200u);
  // Off: the first camera's optical frame.
  options.floor = false;
  options.out = dir / "off";
  extract::Run(options);
  m = ReadManifest(dir / "off", features::kManifestFormat, {1});
  view.extra["base_from_camera"] = m.extra.at("map_from_first_base");
  EXPECT_TRUE(features::BaseFromCamera(view, dir / "off").isApprox(Eigen::Isometry3d::Identity()));
}

TEST(ExtractTool, BadLogFailsWithoutOutput) {
  const fs::path dir = testing::ScratchDir();
  fs::create_directories(dir / "log");
  WriteFileAtomic(dir / "log/manifest.json", std::string("{\"format\": \"strata.log\", "));
  const auto r = testing::RunCommand(testing::ToolPath("extract").string() + " " +
                                     (dir / "log").string() + " --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("manifest.json"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "out/manifest.json"));
  const auto usage =
      testing::RunCommand(testing::ToolPath("extract").string() + " " + (dir / "log").string() +
                          " --out " + (dir / "out").string() + " --every-n 0");
  EXPECT_EQ(usage.exit_code, 2) << usage.output;
}

}  // namespace
}  // namespace strata::extract
