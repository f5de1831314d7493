#include "formats/log/log.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>

#include <opencv2/imgcodecs.hpp>

#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "tests/support/testing.h"

namespace strata::log {
namespace {
namespace fs = std::filesystem;

constexpr float kInf = std::numeric_limits<float>::infinity();

LogInfo SampleInfo() {
  LogInfo info;
  info.name = "sample";
  info.source = "test";
  info.time_base = "test seconds";
  info.odometry_source = "synthetic";
  LaserCalibration laser;
  laser.base_from_laser = {0.1, -0.02, 0.03};
  laser.mount_height_m = 0.3;
  laser.beam_count = 5;
  laser.angle_min_rad = -M_PI / 2;
  laser.angle_increment_rad = M_PI / 4;
  laser.range_min_m = 0.05;
  laser.range_max_m = 80.0;
  info.laser = laser;
  CameraCalibration camera;
  camera.width = 4;
  camera.height = 3;
  camera.fx = 525.0;
  camera.fy = 526.5;
  camera.cx = 1.5;
  camera.cy = 1.0;
  camera.depth_scale = 5000.0;
  camera.depth_max_m = 4.0;
  camera.base_from_camera.translation() = Eigen::Vector3d(0.2, 0.0, 1.1);
  camera.base_from_camera.linear() =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 0.5, 1).normalized()).toRotationMatrix();
  info.camera = camera;
  return info;
}

// Writes a small complete log: 3 odometry samples, 3 scans (one with no-return beams),
// 2 RGB-D frames and a ground-truth file.
void WriteSample(const fs::path& dir) {
  LogWriter w(dir, SampleInfo());
  w.AddOdometry({10.0, {0.0, 0.0, 0.0}});
  w.AddOdometry({10.1, {0.123456789, -0.5, 0.25}});
  w.AddOdometry({10.2, {0.3, -1.0, -3.0}});
  w.AddScan({10.05, {1.0f, 2.5f, kInf, 0.125f, 79.0f}});
  w.AddScan({10.15, {kInf, kInf, kInf, kInf, kInf}});
  w.AddScan({10.25, {3.0f, 3.0f, 3.0f, 3.0f, 3.0f}});
  cv::Mat color(3, 4, CV_8UC3, cv::Scalar(10, 20, 30));
  color.at<cv::Vec3b>(1, 2) = {200, 100, 50};
  cv::Mat depth(3, 4, CV_16UC1, cv::Scalar(5000));
  depth.at<uint16_t>(2, 3) = 0;
  w.AddRgbdFrame(10.07, color, depth);
  w.AddRgbdFrame(10.17, color, depth);
  const fs::path gt = dir.parent_path() / "gt-source.tum";
  WriteFileAtomic(gt, "# strata.trajectory 1\n10.000000000 0 0 0 0 0 0 1\n");
  w.SetGroundTruthFile(gt);
  w.SetProvenance("strata-test", {{"seed", 7}});
  w.Finish();
}

void Patch(const fs::path& file, size_t offset, const void* bytes, size_t n) {
  std::vector<uint8_t> data = ReadFileBytes(file);
  ASSERT_LE(offset + n, data.size());
  std::memcpy(data.data() + offset, bytes, n);
  WriteFileAtomic(file, std::string_view(reinterpret_cast<const char*>(data.data()), data.size()));
}

void Replace(const fs::path& file, const std::string& from, const std::string& to) {
  std::string text = ReadFileText(file);
  const size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
  WriteFileAtomic(file, text);
}

class LogTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::ScratchDir() / "log";
    WriteSample(dir_);
  }
  fs::path dir_;
};

TEST_F(LogTest, RoundTripKeepsEveryValue) {
  const LogReader reader(dir_);
  const LogInfo& info = reader.info();
  EXPECT_EQ(info.name, "sample");
  EXPECT_EQ(info.source, "test");
  EXPECT_EQ(info.time_base, "test seconds");
  EXPECT_EQ(info.odometry_source, "synthetic");
  EXPECT_TRUE(info.has_odometry);
  EXPECT_TRUE(info.has_ground_truth);
  ASSERT_TRUE(info.laser && info.camera);
  EXPECT_EQ(info.laser->beam_count, 5);
  EXPECT_DOUBLE_EQ(info.laser->base_from_laser.x, 0.1);
  EXPECT_DOUBLE_EQ(info.laser->base_from_laser.yaw, 0.03);
  EXPECT_DOUBLE_EQ(info.laser->angle_min_rad, -M_PI / 2);
  EXPECT_DOUBLE_EQ(info.laser->range_max_m, 80.0);
  EXPECT_DOUBLE_EQ(info.camera->fy, 526.5);
  EXPECT_DOUBLE_EQ(info.camera->depth_scale, 5000.0);
  EXPECT_TRUE(info.camera->base_from_camera.isApprox(SampleInfo().camera->base_from_camera, 1e-12));

  const auto odometry = reader.ReadOdometry();
  ASSERT_EQ(odometry.size(), 3u);
  EXPECT_NEAR(odometry[1].stamp, 10.1, 1e-12);
  EXPECT_NEAR(odometry[1].odom_from_base.x, 0.123456789, 1e-12);
  EXPECT_NEAR(odometry[2].odom_from_base.yaw, -3.0, 1e-12);

  const auto scans = reader.ReadScans();
  ASSERT_EQ(scans.size(), 3u);
  EXPECT_EQ(scans[0].stamp, 10.05);  // binary: exact
  EXPECT_EQ(scans[0].ranges, (std::vector<float>{1.0f, 2.5f, kInf, 0.125f, 79.0f}));
  for (float r : scans[1].ranges) EXPECT_TRUE(std::isinf(r) && r > 0);

  const auto frames = reader.ReadRgbdIndex();
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].color_path, "rgbd/000000-color.png");
  EXPECT_EQ(frames[1].depth_path, "rgbd/000001-depth.png");
  const cv::Mat color = reader.LoadColor(frames[1]);
  const cv::Mat depth = reader.LoadDepth(frames[1]);
  ASSERT_EQ(color.type(), CV_8UC3);
  ASSERT_EQ(depth.type(), CV_16UC1);
  EXPECT_EQ(color.at<cv::Vec3b>(1, 2), cv::Vec3b(200, 100, 50));
  EXPECT_EQ(depth.at<uint16_t>(0, 0), 5000);
  EXPECT_EQ(depth.at<uint16_t>(2, 3), 0);
  ASSERT_TRUE(reader.GroundTruthPath());
  const trajectory::Trajectory truth = reader.ReadGroundTruth();
  ASSERT_EQ(truth.size(), 1u);
  EXPECT_EQ(truth[0].stamp, 10.0);
  EXPECT_EQ(ReadFileText(*reader.GroundTruthPath()),
            "# strata.trajectory 1\n10.000000000 0 0 0 0 0 0 1\n");
}

TEST_F(LogTest, ScansFileHasTheDocumentedBytes) {
  const std::vector<uint8_t> bytes = ReadFileBytes(dir_ / "scans.bin");
  const size_t payload = 4 + 8 + 3 * (8 + 5 * 4);
  ASSERT_EQ(bytes.size(), 32 + payload);
  EXPECT_EQ(std::string(bytes.begin() + 8, bytes.begin() + 12), "SCAN");
  EXPECT_EQ(bytes[4], 1);  // major
  uint32_t beams;
  uint64_t count;
  double stamp;
  float range;
  std::memcpy(&beams, bytes.data() + 32, 4);
  std::memcpy(&count, bytes.data() + 36, 8);
  std::memcpy(&stamp, bytes.data() + 44, 8);
  std::memcpy(&range, bytes.data() + 52 + 8, 4);  // third beam of the first scan
  EXPECT_EQ(beams, 5u);
  EXPECT_EQ(count, 3u);
  EXPECT_EQ(stamp, 10.05);
  EXPECT_TRUE(std::isinf(range));
  EXPECT_EQ(ReadFileText(dir_ / "odometry.txt").substr(0, 20), "# strata.odometry 1\n");
  EXPECT_EQ(ReadFileText(dir_ / "rgbd.txt").substr(0, 22), "# strata.rgbd_index 1\n");
}

TEST_F(LogTest, OutputIsDeterministic) {
  const fs::path again = dir_.parent_path() / "again";
  WriteSample(again);
  for (const char* f : {"manifest.json", "scans.bin", "odometry.txt", "rgbd.txt",
                        "rgbd/000000-color.png", "rgbd/000001-depth.png"}) {
    EXPECT_EQ(ReadFileBytes(dir_ / f), ReadFileBytes(again / f)) << f;
  }
  const Json manifest = ReadJsonFile(dir_ / "manifest.json");
  EXPECT_EQ(manifest["format"], "strata.log");
  EXPECT_EQ(manifest["version"], 1);
  EXPECT_EQ(manifest["counts"]["scans"], 3);
  EXPECT_EQ(manifest["options"]["seed"], 7);
}

TEST(ResolveSensor, AutoPrefersLaserThenCameraAndNamesWhatIsMissing) {
  LogInfo both;
  both.laser = LaserCalibration{};
  both.camera = CameraCalibration{};
  LogInfo laser_only;
  laser_only.laser = LaserCalibration{};
  LogInfo camera_only;
  camera_only.camera = CameraCalibration{};
  const fs::path m = "log/manifest.json";
  EXPECT_EQ(ResolveSensor("auto", both, m), "laser");
  EXPECT_EQ(ResolveSensor("auto", camera_only, m), "visual");
  EXPECT_EQ(ResolveSensor("visual", both, m), "visual");
  EXPECT_EQ(ResolveSensor("laser", laser_only, m), "laser");
  EXPECT_EQ(testing::ErrorMessage([&] { ResolveSensor("visual", laser_only, m); }),
            "log/manifest.json: --sensor visual: the log has no RGB-D frames");
  EXPECT_EQ(testing::ErrorMessage([&] { ResolveSensor("laser", camera_only, m); }),
            "log/manifest.json: --sensor laser: the log has no laser scans");
  EXPECT_EQ(testing::ErrorMessage([&] { ResolveSensor("auto", LogInfo{}, m); }),
            "log/manifest.json: the log has neither laser scans nor RGB-D frames");
  EXPECT_THROW(ResolveSensor("sonar", both, m), UsageError);
}

TEST(LogWriter, WithoutFinishLeavesNoManifest) {
  const fs::path dir = testing::ScratchDir() / "log";
  {
    LogWriter w(dir, SampleInfo());
    w.AddOdometry({1.0, {}});
  }
  EXPECT_FALSE(fs::exists(dir / "manifest.json"));
  EXPECT_CONTAINS(testing::ErrorMessage([&] { LogReader r(dir); }), "manifest.json");
}

TEST(LogWriter, RefusesBadSamples) {
  const fs::path dir = testing::ScratchDir() / "log";
  LogWriter w(dir, SampleInfo());
  w.AddScan({1.0, {1, 1, 1, 1, 1}});
  EXPECT_CONTAINS(testing::ErrorMessage([&] {
                    w.AddScan({2.0, {1, 1, 1}});
                  }),
                  "has 3 ranges, expected 5");
  EXPECT_CONTAINS(testing::ErrorMessage([&] { w.AddScan({0.5, {1, 1, 1, 1, 1}}); }), "not after");
  EXPECT_CONTAINS(testing::ErrorMessage([&] {
                    w.AddScan({3.0, {1, NAN, 1, 1, 1}});
                  }),
                  "invalid range");
  EXPECT_CONTAINS(testing::ErrorMessage([&] { w.AddOdometry({1.0, {NAN, 0, 0}}); }), "not finite");
  RgbdFrame escaping{5.0, "../x.png", "../y.png"};
  EXPECT_CONTAINS(testing::ErrorMessage([&] { w.AddRgbdFrameFiles(escaping); }),
                  "inside the log folder");
}

// --- bad input: each error names the file and the line or offset, and what was expected ---

TEST_F(LogTest, TruncatedScansFile) {
  std::vector<uint8_t> bytes = ReadFileBytes(dir_ / "scans.bin");
  bytes.resize(bytes.size() - 7);
  WriteFileAtomic(dir_ / "scans.bin",
                  std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  const LogReader reader(dir_);
  EXPECT_CONTAINS(testing::ErrorMessage([&] { reader.ReadScans(); }),
                  "scans.bin: offset 24: payload size");
  EXPECT_CONTAINS(testing::ErrorMessage([&] { reader.ReadScans(); }), "truncated");
}

TEST_F(LogTest, TruncatedScanInsideAConsistentHeader) {
  // Header payload size made consistent with the cut: the scan count then claims too much.
  std::vector<uint8_t> bytes = ReadFileBytes(dir_ / "scans.bin");
  bytes.resize(bytes.size() - 10);
  const uint64_t payload = bytes.size() - 32;
  std::memcpy(bytes.data() + 24, &payload, 8);
  WriteFileAtomic(dir_ / "scans.bin",
                  std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  EXPECT_CONTAINS(testing::ErrorMessage([&] { LogReader(dir_).ReadScans(); }),
                  "scans.bin: offset 36: scan count of 3 needs more than");
}

TEST_F(LogTest, WrongMagic) {
  Patch(dir_ / "scans.bin", 1, "X", 1);
  EXPECT_CONTAINS(testing::ErrorMessage([&] { LogReader(dir_).ReadScans(); }),
                  "scans.bin: offset 0: not a strata binary file (wrong magic)");
}

TEST_F(LogTest, UnknownMajorVersion) {
  const uint8_t major = 2;
  Patch(dir_ / "scans.bin", 4, &major, 1);
  EXPECT_CONTAINS(testing::ErrorMessage([&] { LogReader(dir_).ReadScans(); }),
                  "scans.bin: offset 4: major version 2 of SCAN files is not supported");
}

TEST_F(LogTest, UnknownManifestVersion) {
  Replace(dir_ / "manifest.json", "\"version\": 1,", "\"version\": 3,");
  EXPECT_CONTAINS(testing::ErrorMessage([&] { LogReader r(dir_); }),
                  "manifest.json: strata.log version 3 is not supported (this build reads "
                  "version 1)");
}

TEST_F(LogTest, UnknownOdometryVersion) {
  Replace(dir_ / "odometry.txt", "# strata.odometry 1", "# strata.odometry 9");
  EXPECT_CONTAINS(testing::ErrorMessage([&] { LogReader(dir_).ReadOdometry(); }),
                  "odometry.txt:1: strata.odometry version 9 is not supported");
}

TEST_F(LogTest, NanAndInfInOdometry) {
  Replace(dir_ / "odometry.txt", "0.123456789", "nan");
  EXPECT_CONTAINS(testing::ErrorMessage([&] { LogReader(dir_).ReadOdometry(); }),
                  "odometry.txt:4: x is 'nan', expected a finite number");
  Replace(dir_ / "odometry.txt", "nan", "-inf");
  EXPECT_CONTAINS(testing::ErrorMessage([&] { LogReader(dir_).ReadOdometry(); }),
                  "odometry.txt:4: x is '-inf', expected a finite number");
  Replace(dir_ / "odometry.txt", "-inf", "0.5abc");
  EXPECT_CONTAINS(testing::ErrorMessage([&] { LogReader(dir_).ReadOdometry(); }),
                  "odometry.txt:4: expected a number for x, found '0.5abc'");
}

TEST_F(LogTest, TruncatedOdometryLine) {
  Replace(dir_ / "odometry.txt", "0.123456789 -0.500000000", "0.123456789");
  EXPECT_CONTAINS(testing::ErrorMessage([&] { LogReader(dir_).ReadOdometry(); }),
                  "odometry.txt:4: expected 4 fields 'stamp x y yaw', found 3");
}

TEST_F(LogTest, NanInScans) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const size_t offset = 32 + 12 + (8 + 20) + 8 + 4;  // scan 1, beam 1
  Patch(dir_ / "scans.bin", offset, &nan, 4);
  EXPECT_CONTAINS(testing::ErrorMessage([&] { LogReader(dir_).ReadScans(); }),
                  "scans.bin: offset " + std::to_string(offset) + ": scan 1 beam 1: range nan");
  const double inf = std::numeric_limits<double>::infinity();
  Patch(dir_ / "scans.bin", 32 + 12, &inf, 8);
  EXPECT_CONTAINS(testing::ErrorMessage([&] { LogReader(dir_).ReadScans(); }),
                  "scans.bin: offset 44: scan stamp is not finite");
}

TEST_F(LogTest, WrongBeamCount) {
  const uint32_t beams = 4;
  Patch(dir_ / "scans.bin", 32, &beams, 4);
  EXPECT_CONTAINS(testing::ErrorMessage([&] { LogReader(dir_).ReadScans(); }),
                  "scans.bin: offset 32: beam count 4 differs from the manifest's 5");
}

TEST_F(LogTest, StampsGoingBackwards) {
  Replace(dir_ / "odometry.txt", "10.200000 ", "10.050000 ");
  EXPECT_CONTAINS(testing::ErrorMessage([&] { LogReader(dir_).ReadOdometry(); }),
                  "odometry.txt:5: stamp 10.050000000 is not after the previous stamp "
                  "10.100000000");
  const double early = 10.0;
  const size_t scan2 = 32 + 12 + 2 * (8 + 20);
  Patch(dir_ / "scans.bin", scan2, &early, 8);
  EXPECT_CONTAINS(testing::ErrorMessage([&] { LogReader(dir_).ReadScans(); }),
                  "scans.bin: offset " + std::to_string(scan2) +
                      ": scan 2 stamp 10.000000000 is "
                      "not after");
  Replace(dir_ / "rgbd.txt", "10.170000 ", "10.070000 ");
  EXPECT_CONTAINS(testing::ErrorMessage([&] { LogReader(dir_).ReadRgbdIndex(); }),
                  "rgbd.txt:3: stamp");
}

TEST_F(LogTest, MissingImage) {
  fs::remove(dir_ / "rgbd/000001-depth.png");
  EXPECT_CONTAINS(testing::ErrorMessage([&] { LogReader(dir_).ReadRgbdIndex(); }),
                  "rgbd.txt:3: image 'rgbd/000001-depth.png' is missing");
}

TEST_F(LogTest, ImagePathEscapingTheFolder) {
  Replace(dir_ / "rgbd.txt", "rgbd/000000-color.png", "../../etc/passwd");
  EXPECT_CONTAINS(testing::ErrorMessage([&] { LogReader(dir_).ReadRgbdIndex(); }),
                  "rgbd.txt:2: image path '../../etc/passwd' must be relative and stay inside");
  Replace(dir_ / "rgbd.txt", "../../etc/passwd", "/etc/passwd");
  EXPECT_CONTAINS(testing::ErrorMessage([&] { LogReader(dir_).ReadRgbdIndex(); }),
                  "rgbd.txt:2: image path '/etc/passwd' must be relative");
}

TEST_F(LogTest, AbsurdDeclaredSizesAreRefusedBeforeAllocating) {
  const uint64_t count = uint64_t{1} << 60;
  Patch(dir_ / "scans.bin", 36, &count, 8);
  EXPECT_CONTAINS(testing::ErrorMessage([&] { LogReader(dir_).ReadScans(); }),
                  "scans.bin: offset 36: scan count of 1152921504606846976 needs more than");
  const uint32_t beams = 0xFFFFFFFF;
  Patch(dir_ / "scans.bin", 32, &beams, 4);
  EXPECT_CONTAINS(testing::ErrorMessage([&] { LogReader(dir_).ReadScans(); }),
                  "beam count 4294967295 differs");
  Replace(dir_ / "manifest.json", "\"beam_count\": 5", "\"beam_count\": 99999999");
  EXPECT_CONTAINS(testing::ErrorMessage([&] { LogReader r(dir_); }),
                  "manifest.json: /calibration/laser/beam_count 99999999 is outside 1..65536");
  Replace(dir_ / "manifest.json", "\"width\": 4", "\"width\": 1000000");
  Replace(dir_ / "manifest.json", "\"beam_count\": 99999999", "\"beam_count\": 5");
  EXPECT_CONTAINS(testing::ErrorMessage([&] { LogReader r(dir_); }),
                  "image size 1000000x3 is outside");
}

TEST_F(LogTest, ChangedStreamIsDetected) {
  Replace(dir_ / "odometry.txt", "-3.000000000000", "-2.000000000000");
  EXPECT_CONTAINS(testing::ErrorMessage([&] { LogReader(dir_).ReadOdometry(); }),
                  "odometry.txt: content does not match the SHA-256");
}

TEST_F(LogTest, MalformedGroundTruthIsRefused) {
  const fs::path bad = dir_.parent_path() / "bad.tum";
  WriteFileAtomic(bad, "1 0 0 0 0 0 0 1\n2 0 0 nan 0 0 0 1\n");
  LogWriter w(dir_.parent_path() / "other", SampleInfo());
  EXPECT_CONTAINS(testing::ErrorMessage([&] { w.SetGroundTruthFile(bad); }),
                  "bad.tum:2: tz is 'nan', expected a finite number");
  Replace(dir_ / "groundtruth.tum", "0 0 0 0 0 0 1\n", "0 0 0 0 0 0 1\n9 0 0 0 0 0 0 1\n");
  EXPECT_CONTAINS(testing::ErrorMessage([&] { LogReader(dir_).ReadGroundTruth(); }),
                  "groundtruth.tum:3: timestamp 9 is before the previous");
}

// Every corrupted byte is refused with a strata::Error (a parse error, or the SHA-256 check),
// never a crash, another exception or a huge allocation.
TEST_F(LogTest, CorruptedBytesAreAlwaysAnError) {
  const std::vector<uint8_t> scans = ReadFileBytes(dir_ / "scans.bin");
  const std::vector<uint8_t> odometry = ReadFileBytes(dir_ / "odometry.txt");
  uint64_t state = 12345;
  auto next = [&] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return state >> 33;
  };
  int errors = 0;
  for (int i = 0; i < 400; ++i) {
    const bool binary = i % 2 == 0;
    std::vector<uint8_t> bytes = binary ? scans : odometry;
    const size_t at = next() % bytes.size();
    const uint8_t value = static_cast<uint8_t>(next());
    if (bytes[at] == value) continue;
    bytes[at] = value;
    const fs::path file = dir_ / (binary ? "scans.bin" : "odometry.txt");
    WriteFileAtomic(file,
                    std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
    const LogReader reader(dir_);
    try {
      if (binary) {
        reader.ReadScans();
      } else {
        reader.ReadOdometry();
      }
      ADD_FAILURE() << "byte " << at << " changed and accepted";
    } catch (const Error& e) {
      ++errors;
      EXPECT_NE(std::string(e.what()).find(file.filename().string()), std::string::npos)
          << e.what();
    }
  }
  EXPECT_GT(errors, 350);
  WriteFileAtomic(dir_ / "scans.bin",
                  std::string_view(reinterpret_cast<const char*>(scans.data()), scans.size()));
}

TEST_F(LogTest, DepthOfTheWrongType) {
  cv::Mat eight(3, 4, CV_8UC1, cv::Scalar(1));
  ASSERT_TRUE(cv::imwrite((dir_ / "rgbd/000000-depth.png").string(), eight));
  const LogReader reader(dir_);
  const auto frames = reader.ReadRgbdIndex();
  EXPECT_CONTAINS(testing::ErrorMessage([&] { reader.LoadDepth(frames[0]); }),
                  "000000-depth.png: depth image must be 16-bit single-channel");
}

}  // namespace
}  // namespace strata::log
