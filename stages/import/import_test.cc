// strata-import on the real datasets (label realdata) and on bad input written here.
#include <gtest/gtest.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include <opencv2/imgcodecs.hpp>

#include "common/file_io.h"
#include "common/manifest.h"
#include "common/text.h"
#include "formats/log/log.h"
#include "formats/posegraph/posegraph.h"
#include "formats/trajectory/tum.h"
#include "stages/import/import.h"
#include "tests/support/testing.h"

namespace strata::import {
namespace {
namespace fs = std::filesystem;
using testing::RunCommand;
using testing::ShellQuoted;

testing::CommandResult Import(const std::string& args) {
  return RunCommand(ShellQuoted(testing::ToolPath("import")) + " " + args + " 2>&1");
}

// Runs an import that must fail: exit 1, the message, and no manifest in the output folder.
void ExpectFailure(const std::string& args, const fs::path& out, const std::string& message) {
  SCOPED_TRACE(message);
  const testing::CommandResult r = Import(args + " --out " + ShellQuoted(out));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_CONTAINS(r.output, message);
  EXPECT_FALSE(fs::exists(out / "manifest.json"));
}

log::LogReader ImportOk(const std::string& args, const fs::path& out) {
  const testing::CommandResult r = Import(args + " --out " + ShellQuoted(out));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return log::LogReader(out);
}

double Wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

// ---------------------------------------------------------------------------------------------
// CARMEN, real data

TEST(ImportCarmen, MitCsailRawLog) {
  STRATA_DATA_OR_SKIP(clf, "carmen/mit-csail/mit-csail.clf");
  const fs::path out = testing::ScratchDir() / "log";
  const log::LogReader log = ImportOk("carmen " + ShellQuoted(clf), out);
  ASSERT_TRUE(log.info().laser);
  const log::LaserCalibration& laser = *log.info().laser;
  EXPECT_EQ(laser.beam_count, 361);
  EXPECT_DOUBLE_EQ(laser.angle_min_rad, -std::numbers::pi / 2);
  EXPECT_DOUBLE_EQ(laser.angle_increment_rad, std::numbers::pi / 360);
  EXPECT_FLOAT_EQ(laser.range_max_m, 81.91f);
  EXPECT_FALSE(log.info().has_ground_truth);
  const auto scans = log.ReadScans();
  ASSERT_EQ(scans.size(), 1988u);
  // Each reading keeps its own ipc_timestamp, exactly as written.
  EXPECT_EQ(scans.front().stamp, 1134864629.895182);
  EXPECT_EQ(scans.back().stamp, 1134865053.892206);
  // First line: "FLASER 361 1.40 1.39 ... 1.31 81.91 ..." — reading 25 is the first 81.91.
  EXPECT_FLOAT_EQ(scans[0].ranges[0], 1.40f);
  EXPECT_FLOAT_EQ(scans[0].ranges[23], 1.31f);
  EXPECT_TRUE(std::isinf(scans[0].ranges[24]));
  int64_t no_return = 0;
  for (const auto& s : scans) {
    for (float r : s.ranges) {
      no_return += std::isinf(r);
      EXPECT_FALSE(r >= 81.9f && std::isfinite(r));
    }
  }
  EXPECT_EQ(no_return, 23711);
  // Odometry from the FLASER pose fields (no ODOM lines): one sample per scan, same stamps.
  const auto odometry = log.ReadOdometry();
  ASSERT_EQ(odometry.size(), 1988u);
  EXPECT_EQ(odometry.back().stamp, scans.back().stamp);
  EXPECT_DOUBLE_EQ(odometry.back().odom_from_base.x, 597.816512);
  EXPECT_DOUBLE_EQ(odometry.back().odom_from_base.y, -3.220376);
  EXPECT_DOUBLE_EQ(odometry.back().odom_from_base.yaw, -1.412351);
  const Json manifest = ReadJsonFile(out / "manifest.json");
  EXPECT_EQ(manifest["options"]["odometry"], "laser-pose");
  EXPECT_EQ(manifest["inputs"][0]["role"], "carmen");
}

TEST(ImportCarmen, IntelCorrectedLogStampsLandOnTheRelations) {
  STRATA_DATA_OR_SKIP(gz, "carmen/corrected/intel-corrected.log.gz");
  STRATA_DATA_OR_SKIP(relations, "carmen/intel/intel.relations");
  const fs::path dir = testing::ScratchDir();
  // Four scans have stamps that go backwards (e.g. 940.654 then 940.54 at line 5647).
  ExpectFailure("carmen " + ShellQuoted(gz), dir / "strict",
                "intel-corrected.log.gz:5647: FLASER stamp 940.540000 is not after the previous "
                "one 940.654000 (line 5638)");
  const log::LogReader log =
      ImportOk("carmen " + ShellQuoted(gz) + " --unordered-stamps drop --time-offset 976052857.337",
               dir / "log");
  EXPECT_EQ(log.info().laser->beam_count, 180);
  EXPECT_DOUBLE_EQ(log.info().laser->angle_increment_rad, std::numbers::pi / 180);
  const auto scans = log.ReadScans();
  EXPECT_EQ(scans.size(), 906u);  // 910 FLASER lines, 4 dropped
  const Json manifest = ReadJsonFile(dir / "log/manifest.json");
  EXPECT_EQ(manifest["report"]["dropped_scan_lines"], Json({5638, 10796, 11181, 12927}));
  EXPECT_EQ(manifest["options"]["odometry"], "increments");
  ASSERT_TRUE(log.GroundTruthPath());
  const trajectory::Trajectory truth = trajectory::ReadTum(*log.GroundTruthPath());
  ASSERT_EQ(truth.size(), scans.size());
  // First FLASER: stamp 32.9068, pose 0.600266 -0.0320327 -0.354665.
  EXPECT_NEAR(truth[0].stamp, 976052890.2438, 1e-6);
  EXPECT_EQ(truth[0].stamp, scans[0].stamp);
  EXPECT_NEAR(truth[0].pose.translation().x(), 0.600266, 1e-9);
  // (quaternions are written with 9 decimals)
  EXPECT_NEAR(Eigen::AngleAxisd(truth[0].pose.rotation()).angle(), 0.354665, 5e-9);
  // The offset puts the scans on intel.relations' clock: both ends of 193 relations are within
  // 0.1 s of a scan (195 with all 910 scans, as SOURCES.md says).
  std::vector<double> stamps;
  for (const auto& s : scans) stamps.push_back(s.stamp);
  auto near = [&](double t) {
    const auto it = std::lower_bound(stamps.begin(), stamps.end(), t);
    return (it != stamps.end() && *it - t <= 0.1) || (it != stamps.begin() && t - *(it - 1) <= 0.1);
  };
  const std::string text = ReadFileText(relations);
  int matched = 0, total = 0;
  text::Lines lines(text);
  std::string_view line;
  while (lines.Next(&line)) {
    const auto f = text::Fields(line);
    if (f.size() != 8) continue;
    double t1 = 0, t2 = 0;
    ASSERT_TRUE(text::ParseDouble(f[0], &t1) && text::ParseDouble(f[1], &t2));
    ++total;
    matched += near(t1) && near(t2);
  }
  EXPECT_EQ(total, 2984);
  EXPECT_EQ(matched, 193);
}

// The corrected logs' ODOM lines re-anchor on each corrected pose and then integrate the wheel
// odometry: the imported increments are real odometry, not the ground truth.
TEST(ImportCarmen, AcesCorrectedLogOdometryIsRealNotTheTruth) {
  STRATA_DATA_OR_SKIP(gz, "carmen/corrected/aces-corrected.log.gz");
  const fs::path out = testing::ScratchDir() / "log";
  const log::LogReader log = ImportOk("carmen " + ShellQuoted(gz), out);
  const auto scans = log.ReadScans();
  const auto odometry = log.ReadOdometry();
  const trajectory::Trajectory truth = trajectory::ReadTum(*log.GroundTruthPath());
  ASSERT_EQ(scans.size(), 440u);
  ASSERT_EQ(odometry.size(), 440u);
  ASSERT_EQ(truth.size(), 440u);
  EXPECT_EQ(scans.front().stamp, 21.0199);
  EXPECT_FLOAT_EQ(log.info().laser->range_max_m, 50.0f);
  double distance = 0, trans_error = 0, turned = 0, rot_error = 0;
  for (size_t i = 1; i < truth.size(); ++i) {
    const Eigen::Isometry3d dt = truth[i - 1].pose.inverse() * truth[i].pose;
    const Pose2 d = Between(odometry[i - 1].odom_from_base, odometry[i].odom_from_base);
    const double true_yaw = std::atan2(dt.linear()(1, 0), dt.linear()(0, 0));
    distance += dt.translation().head<2>().norm();
    turned += std::abs(true_yaw);
    trans_error += (dt.translation().head<2>() - Eigen::Vector2d(d.x, d.y)).norm();
    rot_error += std::abs(Wrap(true_yaw - d.yaw));
  }
  // Measured: 25.95 m of increment error over 323.2 m (8.0 %), 11.97 rad over 117.4 rad (10.2 %).
  EXPECT_NEAR(distance, 323.2, 0.1);
  EXPECT_NEAR(trans_error / distance, 0.080, 0.002);
  EXPECT_NEAR(rot_error / turned, 0.102, 0.002);
}

TEST(ImportCarmen, SyntheticOdometryFollowsTheNoiseModelAndTheSeed) {
  STRATA_DATA_OR_SKIP(gz, "carmen/corrected/aces-corrected.log.gz");
  const fs::path dir = testing::ScratchDir();
  const std::string args = "carmen " + ShellQuoted(gz) +
                           " --odometry synthetic --noise-trans 0.1 --noise-rot 0.05 "
                           "--noise-rot-per-m 0 --noise-scale-bias 0 --noise-yaw-bias 0";
  const log::LogReader a = ImportOk(args + " --seed 5", dir / "a");
  ImportOk(args + " --seed 5", dir / "b");
  ImportOk(args + " --seed 6", dir / "c");
  EXPECT_EQ(ReadFileText(dir / "a/odometry.txt"), ReadFileText(dir / "b/odometry.txt"));
  EXPECT_EQ(ReadFileText(dir / "a/manifest.json"), ReadFileText(dir / "b/manifest.json"));
  EXPECT_NE(ReadFileText(dir / "a/odometry.txt"), ReadFileText(dir / "c/odometry.txt"));
  const Json manifest = ReadJsonFile(dir / "a/manifest.json");
  EXPECT_EQ(manifest["options"]["seed"], 5);
  EXPECT_EQ(manifest["options"]["odometry_noise"]["trans_per_m"], 0.1);
  EXPECT_CONTAINS(manifest["odometry_source"].get<std::string>(), "synthetic");
  // Normalised errors (error / sigma) of the increments have unit variance.
  const auto odometry = a.ReadOdometry();
  const trajectory::Trajectory truth = trajectory::ReadTum(*a.GroundTruthPath());
  double sum_sq_t = 0, sum_sq_r = 0;
  int n_t = 0, n_r = 0;
  for (size_t i = 1; i < truth.size(); ++i) {
    const Eigen::Isometry3d dt = truth[i - 1].pose.inverse() * truth[i].pose;
    const double true_yaw = std::atan2(dt.linear()(1, 0), dt.linear()(0, 0));
    const Pose2 d = Between(odometry[i - 1].odom_from_base, odometry[i].odom_from_base);
    const double dist = dt.translation().head<2>().norm();
    if (dist > 0.05) {
      sum_sq_t += std::pow((d.x - dt.translation().x()) / (0.1 * dist), 2) +
                  std::pow((d.y - dt.translation().y()) / (0.1 * dist), 2);
      n_t += 2;
    }
    if (std::abs(true_yaw) > 0.05) {
      sum_sq_r += std::pow(Wrap(d.yaw - true_yaw) / (0.05 * std::abs(true_yaw)), 2);
      ++n_r;
    }
  }
  ASSERT_GT(n_t, 300);
  ASSERT_GT(n_r, 200);
  EXPECT_NEAR(std::sqrt(sum_sq_t / n_t), 1.0, 0.1);
  EXPECT_NEAR(std::sqrt(sum_sq_r / n_r), 1.0, 0.15);
}

TEST(ImportCarmen, CsailCorrectedLogNeedsRestamping) {
  STRATA_DATA_OR_SKIP(gz, "carmen/corrected/csail-corrected.log.gz");
  const fs::path dir = testing::ScratchDir();
  // Its stamps are printed as 1.13486e+09: all but 41 are equal.
  ExpectFailure("carmen " + ShellQuoted(gz), dir / "strict",
                "csail-corrected.log.gz:190: FLASER stamp 1134860000.000000 is not after");
  const log::LogReader log = ImportOk("carmen " + ShellQuoted(gz) + " --restamp 0.2", dir / "log");
  const auto scans = log.ReadScans();
  ASSERT_EQ(scans.size(), 406u);
  EXPECT_EQ(log.info().laser->beam_count, 361);
  EXPECT_DOUBLE_EQ(scans[10].stamp, 2.0);
  EXPECT_CONTAINS(log.info().time_base, "synthetic");
  EXPECT_EQ(trajectory::ReadTum(*log.GroundTruthPath()).size(), 406u);
  EXPECT_EQ(log.ReadOdometry().size(), 406u);
}

// ---------------------------------------------------------------------------------------------
// CARMEN, messages and bad input written here

std::string Flaser(int n, double range, double x, double stamp) {
  std::string line = "FLASER ";
  line += std::to_string(n);
  for (int i = 0; i < n; ++i) {
    line += ' ';
    line += std::to_string(range);
  }
  for (int k = 0; k < 2; ++k) {
    line += ' ';
    line += std::to_string(x);
    line += " 0 0";
  }
  line += ' ';
  line += text::FormatStamp(stamp);
  line += " host ";
  line += text::FormatStamp(stamp);
  line += '\n';
  return line;
}

TEST(ImportCarmen, RobotLaserAndOdomMessagesAndGzip) {
  const fs::path dir = testing::ScratchDir();
  // ROBOTLASER1 type start fov res max_range accuracy remission_mode n r.. m laser_pose
  // robot_pose tv rv fsd ssd turn_axis ipc host logger
  std::string text = "# a comment\nPARAM robot_frontlaser_offset 0.2 host 0\n";
  text += "ODOM 0 0 0 0.1 0 0 99.5 host 99.5\n";
  for (int k = 0; k < 3; ++k) {
    const double x = 0.1 * k;
    text += "ROBOTLASER1 0 -1.5 3.0 0.75 8.0 0.01 0 5 1.0 8.0 2.5 9.0 3.0 0 " +
            std::to_string(x + 0.2) + " 0.05 0 " + std::to_string(x) + " 0 0 0.1 0 0.5 0.5 0 " +
            std::to_string(100 + k) + " host 0\n";
    text += "ODOM " + std::to_string(x + 0.05) + " 0 0 0.1 0 0 " + std::to_string(100.5 + k) +
            " host 0\n";
  }
  text += "TRUEPOS 1 2 3\n";
  const fs::path plain = dir / "robot.log";
  WriteFileAtomic(plain, text);
  // The same log gzip-compressed (read through zlib whatever the extension).
  const fs::path gz = dir / "robot.clf.gz";
  gzFile f = gzopen(gz.c_str(), "wb");
  ASSERT_NE(f, nullptr);
  ASSERT_EQ(gzwrite(f, text.data(), static_cast<unsigned>(text.size())),
            static_cast<int>(text.size()));
  ASSERT_EQ(gzclose(f), Z_OK);
  for (const fs::path& input : {plain, gz}) {
    const fs::path out = dir / ("out-" + input.filename().string());
    const log::LogReader log = ImportOk("carmen " + ShellQuoted(input), out);
    const log::LaserCalibration& laser = *log.info().laser;
    EXPECT_EQ(laser.beam_count, 5);
    EXPECT_DOUBLE_EQ(laser.angle_min_rad, -1.5);
    EXPECT_DOUBLE_EQ(laser.angle_increment_rad, 0.75);
    EXPECT_DOUBLE_EQ(laser.range_max_m, 8.0);
    EXPECT_NEAR(laser.base_from_laser.x, 0.2, 1e-12);  // laser pose - robot pose
    EXPECT_NEAR(laser.base_from_laser.y, 0.05, 1e-12);
    const auto scans = log.ReadScans();
    ASSERT_EQ(scans.size(), 3u);
    EXPECT_EQ(scans[2].stamp, 102.0);
    EXPECT_EQ(scans[0].ranges[0], 1.0f);
    EXPECT_TRUE(std::isinf(scans[0].ranges[1]));  // 8.0 = maximum_range: no return
    EXPECT_EQ(scans[0].ranges[2], 2.5f);
    EXPECT_TRUE(std::isinf(scans[0].ranges[3]));  // 9.0 beyond the maximum range
    const auto odometry = log.ReadOdometry();     // the ODOM lines, with their own stamps
    ASSERT_EQ(odometry.size(), 4u);
    EXPECT_EQ(odometry[0].stamp, 99.5);
    EXPECT_EQ(odometry[3].stamp, 102.5);
    EXPECT_NEAR(odometry[3].odom_from_base.x, 0.25, 1e-12);
    EXPECT_FALSE(log.info().has_ground_truth);
  }
  EXPECT_EQ(ReadFileBytes(dir / "out-robot.log/scans.bin"),
            ReadFileBytes(dir / "out-robot.clf.gz/scans.bin"));
}

TEST(ImportCarmen, RawLaserWithOdomLines) {
  const fs::path dir = testing::ScratchDir();
  // RAWLASER1 type start fov res max_range accuracy remission_mode n r.. m e.. ipc host logger
  std::string text;
  for (int k = 0; k < 4; ++k) {
    const std::string t = std::to_string(50 + k);
    text += "ODOM " + std::to_string(0.5 * k) + " 0.25 0.1 0 0 0 " + t + ".5 host 0\n";
    text += "RAWLASER1 0 -1.0 2.0 0.5 20.0 0.01 0 5 1 2 3 20.0 4 2 100 200 " + t + " host 0\n";
  }
  WriteFileAtomic(dir / "raw.log", text);
  const log::LogReader log = ImportOk("carmen " + ShellQuoted(dir / "raw.log"), dir / "out");
  EXPECT_EQ(log.info().laser->beam_count, 5);
  EXPECT_DOUBLE_EQ(log.info().laser->angle_min_rad, -1.0);
  EXPECT_DOUBLE_EQ(log.info().laser->angle_increment_rad, 0.5);
  const auto scans = log.ReadScans();
  ASSERT_EQ(scans.size(), 4u);
  EXPECT_EQ(scans[3].stamp, 53.0);
  EXPECT_EQ(scans[3].ranges,
            (std::vector<float>{1, 2, 3, std::numeric_limits<float>::infinity(), 4}));
  const auto odometry = log.ReadOdometry();
  ASSERT_EQ(odometry.size(), 4u);
  EXPECT_EQ(odometry[2].stamp, 52.5);
  EXPECT_DOUBLE_EQ(odometry[2].odom_from_base.x, 1.0);
  EXPECT_DOUBLE_EQ(odometry[2].odom_from_base.yaw, 0.1);
  // RAWLASER has no pose: without ODOM lines there is no odometry to import.
  WriteFileAtomic(dir / "noodom.log", "RAWLASER1 0 -1.0 2.0 0.5 20.0 0.01 0 2 1 2 0 7 host 0\n");
  ExpectFailure("carmen " + ShellQuoted(dir / "noodom.log"), dir / "o", "carry no pose");
}

TEST(ImportCarmen, BadInputFailsNamingFileAndLineAndWritesNothing) {
  const fs::path dir = testing::ScratchDir();
  auto write = [&](const std::string& name, const std::string& text) {
    WriteFileAtomic(dir / name, text);
    return ShellQuoted(dir / name);
  };
  const std::string good = Flaser(4, 1.5, 0, 10.0) + Flaser(4, 2.5, 0.1, 10.2);
  {  // truncated line: the last fields are missing
    std::string cut = Flaser(4, 1.5, 0, 10.0);
    cut.resize(cut.size() - 20);
    ExpectFailure("carmen " + write("truncated.clf", good + cut + "\n"), dir / "o1",
                  "truncated.clf:3: FLASER: expected 15 fields");
  }
  // The rest in-process (the same Run the tool calls).
  auto run = [&](const std::string& file, const char* out, const std::string& message) {
    SCOPED_TRACE(message);
    Options options;
    options.source = "carmen";
    options.input = dir / file;
    options.out = dir / out;
    EXPECT_CONTAINS(testing::ErrorMessage([&] { import::Run(options, "strata-import"); }),
                    (dir / message).string());
  };
  write("beams.clf", good + Flaser(5, 1.5, 0.2, 10.4));
  run("beams.clf", "o2",
      "beams.clf:3: FLASER: 5 readings, expected 4 like the first FLASER (line 1)");
  write("garbage.clf", good + "FLASER 4 1 2 x 4 0 0 0 0 0 0 11 h 11\n");
  run("garbage.clf", "o3",
      "garbage.clf:3: FLASER: expected a number for range (field 5), found 'x'");
  write("count.clf", "FLASER 99999999999 1 2\n");
  run("count.clf", "o4",
      "count.clf:1: FLASER: expected a count 0..65536 for the number of readings");
  write("nan.clf", good + "FLASER 4 1 nan 1 1 0 0 0 0 0 0 11 h 11\n");
  run("nan.clf", "o5", "nan.clf:3: FLASER: range (field 4) is 'nan', expected a finite number");
  ExpectFailure(
      "carmen " + write("back.clf", good + Flaser(4, 1.5, 0.2, 10.1)), dir / "o6",
      "back.clf:3: FLASER stamp 10.100000 is not after the previous one 10.200000 (line 2)");
  write("nolaser.clf", "ODOM 0 0 0 0 0 0 1 h 1\n");
  run("nolaser.clf", "o7", "nolaser.clf: no laser messages");
  run("missing.clf", "o8", "missing.clf: no such file");
  {  // a gzip stream cut short
    const fs::path gz = dir / "cut.clf.gz";
    gzFile f = gzopen(gz.c_str(), "wb");
    const std::string big = good + good + good;
    gzwrite(f, big.data(), static_cast<unsigned>(big.size()));
    gzclose(f);
    std::vector<uint8_t> bytes = ReadFileBytes(gz);
    bytes.resize(bytes.size() / 2);
    WriteFileAtomic(gz,
                    std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
    run("cut.clf.gz", "o9", "cut.clf.gz: offset");
  }
  for (const char* o : {"o1", "o2", "o3", "o4", "o5", "o6", "o7", "o8", "o9"}) {
    EXPECT_FALSE(fs::exists(dir / o)) << o;  // nothing written at all
  }
  const testing::CommandResult usage = Import(
      "carmen " + write("ok.clf", good) + " --odometry synthetic --out " + ShellQuoted(dir / "u"));
  EXPECT_EQ(usage.exit_code, 2) << usage.output;
  EXPECT_CONTAINS(usage.output, "needs a corrected log");
}

// ---------------------------------------------------------------------------------------------
// RGB-D

TEST(ImportTum, CabinetKeyframesWithGroundTruth) {
  STRATA_DATA_OR_SKIP(dir, "tum_fr3_cabinet_kf");
  const fs::path out = testing::ScratchDir() / "log";
  const log::LogReader log = ImportOk("tum " + ShellQuoted(dir) + " --preset fr3", out);
  ASSERT_TRUE(log.info().camera);
  const log::CameraCalibration& camera = *log.info().camera;
  EXPECT_EQ(camera.width, 640);
  EXPECT_DOUBLE_EQ(camera.fx, 535.4);
  EXPECT_DOUBLE_EQ(camera.cy, 247.6);
  EXPECT_DOUBLE_EQ(camera.depth_scale, 5000.0);
  EXPECT_TRUE(camera.base_from_camera.isApprox(Eigen::Isometry3d::Identity()));
  const auto frames = log.ReadRgbdIndex();
  ASSERT_EQ(frames.size(), 29u);
  EXPECT_EQ(frames[0].stamp, 1341841278.8427);
  EXPECT_EQ(frames[0].color_path, "rgbd/rgb/0000_rgb_raw.jpg");
  // Images are copied byte for byte.
  EXPECT_EQ(Sha256OfFile(out / frames[28].depth_path),
            Sha256OfFile(dir / "depth/0028_depth_raw.png"));
  const cv::Mat depth = log.LoadDepth(frames[5]);
  EXPECT_EQ(depth.type(), CV_16UC1);
  EXPECT_EQ(log.LoadColor(frames[5]).type(), CV_8UC3);
  // Ground truth at every frame, equal to groundtruth.txt.
  const trajectory::Trajectory truth = trajectory::ReadTum(*log.GroundTruthPath());
  const trajectory::Trajectory source = trajectory::ReadTum(dir / "groundtruth.txt");
  ASSERT_EQ(truth.size(), 29u);
  for (size_t i = 0; i < truth.size(); ++i) {
    EXPECT_EQ(truth[i].stamp, frames[i].stamp);
    EXPECT_LT((truth[i].pose.matrix() - source[i].pose.matrix()).cwiseAbs().maxCoeff(), 1e-8);
  }
  // Without --preset the folder's intrinsics.txt gives the same calibration and log.
  ImportOk("tum " + ShellQuoted(dir), out.parent_path() / "again");
  EXPECT_EQ(ReadFileText(out / "rgbd.txt"), ReadFileText(out.parent_path() / "again/rgbd.txt"));
  EXPECT_EQ(ReadFileText(out / "groundtruth.tum"),
            ReadFileText(out.parent_path() / "again/groundtruth.tum"));
}

TEST(ImportIcl, LivingroomAndOpen3dFramesAgreeOnTheirPoses) {
  STRATA_DATA_OR_SKIP(micro, "icl_livingroom1_micro");
  STRATA_DATA_OR_SKIP(o3d, "open3d_testdata_rgbd");
  const fs::path dir = testing::ScratchDir();
  const log::LogReader a = ImportOk("icl " + ShellQuoted(micro), dir / "micro");
  const log::LogReader b = ImportOk("icl " + ShellQuoted(o3d), dir / "o3d");
  EXPECT_EQ(a.ReadRgbdIndex().size(), 60u);
  EXPECT_EQ(b.ReadRgbdIndex().size(), 5u);
  EXPECT_DOUBLE_EQ(a.info().camera->depth_scale, 1000.0);
  EXPECT_DOUBLE_EQ(b.info().camera->cx, 319.5);
  // micro: TUM poses for frames 0-4; open3d: the Redwood trajectory.log of the same frames.
  const trajectory::Trajectory ta = trajectory::ReadTum(*a.GroundTruthPath());
  const trajectory::Trajectory tb = trajectory::ReadTum(*b.GroundTruthPath());
  ASSERT_EQ(ta.size(), 5u);
  ASSERT_EQ(tb.size(), 5u);
  for (size_t i = 0; i < 5; ++i) {
    EXPECT_NEAR(ta[i].stamp, tb[i].stamp, 1e-6);
    EXPECT_LT((ta[i].pose.translation() - tb[i].pose.translation()).norm(), 1e-6);
    EXPECT_LT((ta[i].pose.linear() - tb[i].pose.linear()).norm(), 1e-6);
  }
  EXPECT_LT(
      (tb[0].pose.translation() - Eigen::Vector3d(-0.31057997, 0.57301224, 2.12648002)).norm(),
      1e-7);
  // The mm depth decodes as 16-bit.
  EXPECT_EQ(b.LoadDepth(b.ReadRgbdIndex()[4]).type(), CV_16UC1);
}

// A TUM folder written here: association by nearest stamp and ground-truth interpolation.
class TumFolder : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::ScratchDir() / "tum";
    fs::create_directories(dir_ / "rgb");
    fs::create_directories(dir_ / "depth");
    const cv::Mat color(4, 6, CV_8UC3, cv::Scalar(1, 2, 3));
    const cv::Mat depth(4, 6, CV_16UC1, cv::Scalar(5000));
    std::string rgb = "# rgb\n", dep = "# depth\n", gt = "# gt\n";
    for (int i = 0; i < 5; ++i) {
      const std::string n = std::to_string(i);
      ASSERT_TRUE(cv::imwrite((dir_ / ("rgb/" + n + ".png")).string(), color));
      ASSERT_TRUE(cv::imwrite((dir_ / ("depth/" + n + ".png")).string(), depth));
      const double t = 100.0 + i;
      // rgb 10 ms after depth; the last rgb is 50 ms late (beyond the 20 ms tolerance).
      rgb += text::FormatStamp(t + (i == 4 ? 0.05 : 0.01)) + " rgb/" + n + ".png\n";
      dep += text::FormatStamp(t) + " depth/" + n + ".png\n";
    }
    // Ground truth every 10 ms from 99.9 to 103.5 (x = stamp - 100, a constant yaw rate).
    for (int k = 0; k <= 360; ++k) {
      const double t = 99.9 + 0.01 * k + 0.005;
      const double yaw = 0.1 * (t - 100.0);
      char line[200];
      std::snprintf(line, sizeof line, "%.6f %.9f 0 0 0 0 %.12f %.12f\n", t, t - 100.0,
                    std::sin(yaw / 2), std::cos(yaw / 2));
      gt += line;
    }
    WriteFileAtomic(dir_ / "rgb.txt", rgb);
    WriteFileAtomic(dir_ / "depth.txt", dep);
    WriteFileAtomic(dir_ / "groundtruth.txt", gt);
  }
  fs::path dir_;
};

TEST_F(TumFolder, NearestStampAssociationAndInterpolatedTruth) {
  const fs::path out = dir_.parent_path() / "log";
  const log::LogReader log =
      ImportOk("tum " + ShellQuoted(dir_) + " --fx 5 --fy 5 --cx 3 --cy 2 --depth-scale 5000", out);
  const auto frames = log.ReadRgbdIndex();
  ASSERT_EQ(frames.size(), 4u);  // the 50 ms pair is not associated
  EXPECT_EQ(frames[3].stamp, 103.0);
  EXPECT_EQ(frames[3].color_path, "rgbd/rgb/3.png");
  EXPECT_EQ(log.info().camera->width, 6);  // from the images
  const trajectory::Trajectory truth = trajectory::ReadTum(*log.GroundTruthPath());
  ASSERT_EQ(truth.size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(truth[i].pose.translation().x(), static_cast<double>(i), 1e-9);
    EXPECT_NEAR(Eigen::AngleAxisd(truth[i].pose.rotation()).angle(), 0.1 * i, 1e-9);
  }
  const Json manifest = ReadJsonFile(out / "manifest.json");
  EXPECT_EQ(manifest["report"]["groundtruth_interpolated"], 4);
  // A wider tolerance takes the late pair too.
  const log::LogReader wide =
      ImportOk("tum " + ShellQuoted(dir_) + " --preset fr1 --width 6 --height 4 --tolerance 0.06",
               out / "../w");
  EXPECT_EQ(wide.ReadRgbdIndex().size(), 5u);
}

TEST_F(TumFolder, BadInputFailsNamingFileAndLine) {
  const fs::path out = dir_.parent_path() / "log";
  // Through the tool once (exit code 1), then in-process (the same Run the tool calls).
  const std::string original = ReadFileText(dir_ / "rgb.txt");
  WriteFileAtomic(dir_ / "rgb.txt", original + "105.01 rgb/missing.png\n");
  ExpectFailure("tum " + ShellQuoted(dir_) + " --preset fr3 --width 6 --height 4", out,
                "rgb.txt:7: image 'rgb/missing.png' is missing");
  Options options;
  options.source = "tum";
  options.input = dir_;
  options.out = out;
  options.rgbd.preset = "fr3";
  options.rgbd.width = 6;
  options.rgbd.height = 4;
  auto expect_error = [&](const std::string& message) {
    SCOPED_TRACE(message);
    EXPECT_CONTAINS(testing::ErrorMessage([&] { import::Run(options, "strata-import"); }),
                    dir_.string() + "/" + message);
    EXPECT_FALSE(fs::exists(out));
  };
  WriteFileAtomic(dir_ / "rgb.txt", original + "105.01 ../../etc/passwd\n");
  expect_error("rgb.txt:7: image path '../../etc/passwd' must be relative");
  WriteFileAtomic(dir_ / "rgb.txt", original + "104.01 rgb/1.png\n");
  expect_error("rgb.txt:7: stamp 104.010000 is not after the previous one 104.050000");
  WriteFileAtomic(dir_ / "rgb.txt", original + "nan rgb/1.png\n");
  expect_error("rgb.txt:7: timestamp is 'nan', expected a finite number");
  WriteFileAtomic(dir_ / "rgb.txt", original + "105.5\n");
  expect_error("rgb.txt:7: expected 2 fields 'timestamp filename', found 1");
  WriteFileAtomic(dir_ / "rgb.txt", original);
  ASSERT_TRUE(cv::imwrite((dir_ / "depth/2.png").string(), cv::Mat(4, 6, CV_8UC1, cv::Scalar(1))));
  expect_error("depth.txt:4: depth image 'depth/2.png' is not a 16-bit");
  ASSERT_TRUE(cv::imwrite((dir_ / "depth/2.png").string(), cv::Mat(5, 6, CV_16UC1, cv::Scalar(1))));
  expect_error("depth.txt:4: image 'depth/2.png' is 6x5, expected 6x4");
  WriteFileAtomic(dir_ / "depth/2.png", "not a png");
  expect_error("depth.txt:4: cannot decode image 'depth/2.png'");
  ASSERT_TRUE(cv::imwrite((dir_ / "depth/2.png").string(), cv::Mat(4, 6, CV_16UC1, cv::Scalar(1))));
  WriteFileAtomic(dir_ / "groundtruth.txt", "1 0 0 0 0 0 0 1\n0.5 0 0 0 0 0 0 1\n");
  expect_error("groundtruth.txt:2: timestamp 0.5 is before the previous");
  EXPECT_FALSE(fs::exists(out));
}

// ---------------------------------------------------------------------------------------------
// Pose graphs

TEST(ImportGraph, EveryBenchmarkGraphLoadsWithItsCounts) {
  STRATA_DATA_OR_SKIP(root, "posegraphs");
  struct Expected {
    const char* file;
    size_t nodes, edges;
    bool se2;
  };
  // VERTEX / EDGE line counts (SOURCES.md); edges-only files: the ids their edges use.
  const Expected graphs[] = {
      {"sesync/intel.g2o", 1728, 2512, true},
      {"sesync/CSAIL.g2o", 1045, 1172, true},
      {"sesync/MIT.g2o", 808, 827, true},
      {"sesync/manhattan.g2o", 3500, 5453, true},
      {"sesync/city10000.g2o", 10000, 20687, true},
      {"sesync/kitti_00.g2o", 4541, 4677, true},
      {"sesync/kitti_02.g2o", 4661, 4703, true},
      {"sesync/kitti_05.g2o", 2761, 2826, true},
      {"sesync/sphere2500.g2o", 2500, 4949, false},
      {"sesync/torus3D.g2o", 5000, 9048, false},
      {"sesync/parking-garage.g2o", 1661, 6275, false},
      {"sesync/cubicle.g2o", 5750, 16869, false},
      {"sesync/sphere_bignoise_vertex3.g2o", 2200, 8647, false},
      {"sesync/smallGrid3D.g2o", 125, 297, false},
      {"sesync/tinyGrid3D.g2o", 9, 11, false},
      {"carlone/input_INTEL_g2o.g2o", 1228, 1483, true},
      {"carlone/input_M3500_g2o.g2o", 3500, 5453, true},
      {"carlone/input_M3500b_g2o.g2o", 3500, 5453, true},
      {"toro/CSAIL_P_toro.graph", 1045, 1172, true},
      {"toro/FRH_P_toro.graph", 1316, 2820, true},
  };
  const fs::path dir = testing::ScratchDir();
  size_t files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(root)) files += entry.is_regular_file();
  EXPECT_EQ(files, std::size(graphs));  // every file of the folder is covered
  for (const Expected& e : graphs) {
    SCOPED_TRACE(e.file);
    Options options;
    options.source = std::string(e.file).ends_with(".graph") ? "toro" : "g2o";
    options.input = root / e.file;
    options.out = dir / fs::path(e.file).stem();
    import::Run(options, "strata-import");
    const posegraph::Graph graph = posegraph::ReadGraphFolder(options.out);
    EXPECT_EQ(graph.nodes.size(), e.nodes);
    EXPECT_EQ(graph.edges.size(), e.edges);
    EXPECT_EQ(graph.is_se2(), e.se2);
    const Json manifest = ReadJsonFile(options.out / "manifest.json");
    EXPECT_EQ(manifest["inputs"][0]["sha256"], Sha256OfFile(options.input));
  }
  // Through the tool: the same bytes; a broken file fails with its line and leaves no manifest.
  STRATA_DATA_OR_SKIP(intel, "posegraphs/sesync/intel.g2o");
  const testing::CommandResult cli =
      Import("g2o " + ShellQuoted(intel) + " --out " + ShellQuoted(dir / "cli"));
  ASSERT_EQ(cli.exit_code, 0) << cli.output;
  EXPECT_EQ(ReadFileBytes(dir / "cli/graph.pgr"), ReadFileBytes(dir / "intel/graph.pgr"));
  WriteFileAtomic(dir / "bad.g2o", "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2 0 1 1 0\n");
  ExpectFailure("g2o " + ShellQuoted(dir / "bad.g2o"), dir / "bad", "bad.g2o:3");
  EXPECT_FALSE(fs::exists(dir / "bad"));
}

}  // namespace
}  // namespace strata::import
