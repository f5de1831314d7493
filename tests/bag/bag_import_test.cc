// `strata-import bag` and `make map DATA=<bag>` on the real recordings of data/rosbag (issue 16),
// checked against independent readers: Debian's python3-rosbag (ROS 1), Python's sqlite3 with a
// CDR decoder written in Python (rosbag2, tests/bag/tf_static_chain.py), and bad bags written by
// python3-rosbag and sqlite3 (tests/bag/write_bad_bags.py).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <sstream>

#include <opencv2/core.hpp>

#include "common/file_io.h"
#include "common/manifest.h"
#include "formats/bag/bag.h"
#include "formats/log/log.h"
#include "formats/rosmsg/builtin.h"
#include "formats/rosmsg/decode.h"
#include "formats/rosmsg/messages.h"
#include "tests/bag/rgbd_bags.h"
#include "tests/support/testing.h"

namespace strata {
namespace {
namespace fs = std::filesystem;
using testing::RunCommand;
using testing::ShellQuoted;

testing::CommandResult Import(const std::string& args) {
  return RunCommand(ShellQuoted(testing::ToolPath("import")) + " bag " + args + " 2>&1");
}

log::LogReader ImportOk(const fs::path& bag, const fs::path& out, const std::string& args = "") {
  const testing::CommandResult r =
      Import(ShellQuoted(bag) + " " + args + " --out " + ShellQuoted(out));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return log::LogReader(out);
}

fs::path Tools() { return testing::SourceDir() / "tests" / "bag"; }

double Wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

// Whitespace-separated numbers per line of a command's output.
std::vector<std::vector<double>> Rows(const std::string& text) {
  std::vector<std::vector<double>> rows;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream l(line);
    std::vector<double> row;
    double v;
    while (l >> v) row.push_back(v);
    if (!row.empty()) rows.push_back(row);
  }
  return rows;
}

TEST(BagImport, TurtleBot4Rosbag2ScansOdometryAndLaserMountFromTfStatic) {
  STRATA_DATA_OR_SKIP(folder, "rosbag/ros2/turtlebot4_macfirst_floor_take_2");
  const fs::path out = testing::ScratchDir() / "log";
  const log::LogReader log = ImportOk(folder, out);
  EXPECT_EQ(log.ReadScans().size(), 357u);
  EXPECT_EQ(log.ReadOdometry().size(), 920u);
  ASSERT_TRUE(log.info().laser);
  const log::LaserCalibration& l = *log.info().laser;
  EXPECT_EQ(l.beam_count, 720);
  // The base_link -> rplidar_link chain of /tf_static, read by an independent decoder.
  const testing::CommandResult ref =
      RunCommand("/usr/bin/python3 " + ShellQuoted(Tools() / "tf_static_chain.py") + " " +
                 ShellQuoted(folder / "macfirst_floor_take_2_0.db3") + " base_link rplidar_link");
  ASSERT_EQ(ref.exit_code, 0) << ref.output;
  const std::vector<double> t = Rows(ref.output).at(0);
  ASSERT_EQ(t.size(), 7u);
  const double yaw =
      std::atan2(2 * (t[6] * t[5] + t[3] * t[4]), 1 - 2 * (t[4] * t[4] + t[5] * t[5]));
  EXPECT_NEAR(l.base_from_laser.x, t[0], 1e-12);
  EXPECT_NEAR(l.base_from_laser.y, t[1], 1e-12);
  EXPECT_NEAR(Wrap(l.base_from_laser.yaw - yaw), 0.0, 1e-12);
  EXPECT_NEAR(l.mount_height_m, t[2], 1e-12);
  EXPECT_NEAR(l.base_from_laser.yaw, M_PI / 2, 1e-9);  // the RPLIDAR is mounted turned 90 degrees
  const Json manifest = ParseJson(ReadFileText(out / "manifest.json"), out / "manifest.json");
  EXPECT_EQ(manifest["odometry_source"], "nav_msgs/Odometry on /odom");
  EXPECT_EQ(manifest["report"]["skipped_types"]["/cmd_vel"]["messages"], 192);
  EXPECT_EQ(manifest["report"]["skipped_types"]["/robot_description"]["messages"], 1);
  EXPECT_EQ(manifest["report"]["tf_messages"], 955);
}

TEST(BagImport, ListPrintsTopicsAndTheChoice) {
  STRATA_DATA_OR_SKIP(folder, "rosbag/ros2/turtlebot4_macfirst_floor_take_2");
  const testing::CommandResult r = Import(ShellQuoted(folder) + " --list");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_CONTAINS(r.output, "container:   rosbag2");
  EXPECT_CONTAINS(r.output, "messages:    2425");
  EXPECT_CONTAINS(r.output, "/scan");
  EXPECT_CONTAINS(r.output, "sensor_msgs/msg/LaserScan");
  EXPECT_CONTAINS(r.output, "scans:       /scan");
  EXPECT_CONTAINS(r.output, "odometry:    nav_msgs/Odometry on /odom");
  EXPECT_CONTAINS(r.output, "frames:      base base_link, odom odom");
}

TEST(BagImport, HuskyBz2OdometryEqualsPythonRosbag) {
  STRATA_DATA_OR_SKIP(bag, "rosbag/ros1/husky_robot_localization_test1.bag");
  const fs::path out = testing::ScratchDir() / "log";
  const log::LogReader log = ImportOk(bag, out);
  const std::vector<log::OdometrySample> odom = log.ReadOdometry();
  // Debian's python3-rosbag: header stamps, x, y and yaw, sorted by stamp.
  const std::string script =
      "import math, rosbag\n"
      "rows = []\n"
      "for _, m, _ in rosbag.Bag('" +
      bag.string() +
      "').read_messages("
      "topics=['/husky_velocity_controller/odom']):\n"
      "  q = m.pose.pose.orientation\n"
      "  rows.append((m.header.stamp.to_nsec(), m.pose.pose.position.x, m.pose.pose.position.y,"
      " math.atan2(2*(q.w*q.z + q.x*q.y), 1 - 2*(q.y*q.y + q.z*q.z))))\n"
      "for r in sorted(rows): print('%d %.17g %.17g %.17g' % r)\n";
  const fs::path py = out.parent_path() / "read.py";
  WriteFileAtomic(py, script);
  const testing::CommandResult ref = RunCommand("/usr/bin/python3 " + ShellQuoted(py));
  ASSERT_EQ(ref.exit_code, 0) << ref.output;
  const auto rows = Rows(ref.output);
  ASSERT_EQ(rows.size(), 3952u);
  ASSERT_EQ(odom.size(), rows.size());
  double worst = 0, worst_stamp = 0;
  for (size_t i = 0; i < rows.size(); ++i) {
    worst = std::max({worst, std::abs(odom[i].odom_from_base.x - rows[i][1]),
                      std::abs(odom[i].odom_from_base.y - rows[i][2]),
                      std::abs(Wrap(odom[i].odom_from_base.yaw - rows[i][3]))});
    // A stamp of 1.4e9 s as a double is exact to its last bit only (2.4e-7 s).
    worst_stamp = std::max(worst_stamp, std::abs(odom[i].stamp - rows[i][0] * 1e-9));
  }
  EXPECT_LE(worst, 1e-9);
  EXPECT_LE(worst_stamp, 2 * 2.4e-7);
  std::printf(
      "husky: %zu odometry samples, largest pose difference to python3-rosbag %.3g, "
      "stamps %.3g s\n",
      odom.size(), worst, worst_stamp);
}

// The stream files and the manifest without its inputs (which name the source file).
std::map<std::string, std::string> LogBytes(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const std::string rel = e.path().lexically_relative(dir).generic_string();
    if (rel == "resources.json") continue;  // the run's time and memory, not part of the log
    std::string bytes = ReadFileText(e.path());
    if (rel == "manifest.json") {
      Json m = ParseJson(bytes, e.path());
      m.erase("inputs");
      bytes = m.dump(2);
    }
    files[rel] = bytes;
  }
  return files;
}

TEST(BagImport, TfRecordingAsRos1Lz4AndRosbag2SchemaV4GiveIdenticalLogs) {
  STRATA_DATA_OR_SKIP(ros1, "rosbag/ros1/evo_tf_example.bag");
  STRATA_DATA_OR_SKIP(ros2, "rosbag/ros2/evo_tf_example");
  const fs::path a = testing::ScratchDir() / "ros1";
  const fs::path b = testing::ScratchDir() / "ros2";
  const log::LogReader la = ImportOk(ros1, a);
  ImportOk(ros2, b);
  const auto files_a = LogBytes(a);
  const auto files_b = LogBytes(b);
  ASSERT_EQ(files_a.size(), 2u);  // manifest.json, odometry.txt
  for (const auto& [name, bytes] : files_a) {
    ASSERT_TRUE(files_b.count(name)) << name;
    EXPECT_TRUE(bytes == files_b.at(name)) << name << " differs";
  }
  EXPECT_EQ(files_a.size(), files_b.size());
  // odom -> base_footprint (/tf) then base_footprint -> base_link (/tf_static): every /tf sample.
  EXPECT_EQ(la.ReadOdometry().size(), 517u);
  EXPECT_EQ(la.info().odometry_source, "/tf odom -> base_link");
}

TEST(BagImport, McapOdomTopicAgreesWithItsOdomToBaseTf) {
  STRATA_DATA_OR_SKIP(mcap, "rosbag/mcap/evo_nav2_turtlebot.mcap");
  const fs::path a = testing::ScratchDir() / "odom";
  const fs::path b = testing::ScratchDir() / "tf";
  const std::vector<log::OdometrySample> topic = ImportOk(mcap, a).ReadOdometry();
  const std::vector<log::OdometrySample> tf = ImportOk(mcap, b, "--odom-topic /tf").ReadOdometry();
  ASSERT_GT(topic.size(), 2000u);
  ASSERT_GT(tf.size(), 1000u);
  // At the stamps both have, the poses agree.
  std::map<double, Pose2> by_stamp;
  for (const auto& s : topic) by_stamp[s.stamp] = s.odom_from_base;
  size_t common = 0;
  double worst_m = 0, worst_rad = 0;
  for (const auto& s : tf) {
    const auto it = by_stamp.find(s.stamp);
    if (it == by_stamp.end()) continue;
    ++common;
    worst_m = std::max(
        worst_m, std::hypot(it->second.x - s.odom_from_base.x, it->second.y - s.odom_from_base.y));
    worst_rad = std::max(worst_rad, std::abs(Wrap(it->second.yaw - s.odom_from_base.yaw)));
  }
  std::printf("mcap: %zu /odom, %zu /tf samples, %zu at common stamps: %.3g m, %.3g rad\n",
              topic.size(), tf.size(), common, worst_m, worst_rad);
  EXPECT_GT(common, 1000u);
  EXPECT_LT(worst_m, 1e-6);
  EXPECT_LT(worst_rad, 1e-6);
}

// Every message of a bag's topic decoded through formats/bag + formats/rosmsg.
std::vector<rosmsg::Value> Messages(const fs::path& path, const std::string& topic,
                                    std::vector<rosmsg::Schema>* keep) {
  auto reader = bag::Reader::Open(path);
  std::vector<rosmsg::Value> out;
  bag::MessageView m;
  while (reader->Next(&m)) {
    if (m.connection->topic != topic) continue;
    keep->push_back(rosmsg::ParseDefinition(m.connection->type, m.connection->definition,
                                            rosmsg::Dialect::kRos1, topic));
    rosmsg::CheckAgainstBuiltin(keep->back(), topic);
    out.push_back(rosmsg::Decode(
        keep->back(), std::string_view(reinterpret_cast<const char*>(m.data.data()), m.data.size()),
        rosmsg::Encoding::kRos1, topic));
  }
  return out;
}

double Psnr(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  d.convertTo(d, CV_64F);
  const double mse = cv::mean(d.mul(d))[0];
  return 10.0 * std::log10(255.0 * 255.0 / mse);
}

TEST(BagImport, SpotFramesDecodeToTheSamePictureFromRawAndCompressedBags) {
  STRATA_DATA_OR_SKIP(raw, "rosbag/ros1/spot_image_transport_raw.bag");
  STRATA_DATA_OR_SKIP(compressed, "rosbag/ros1/spot_image_transport_compressed.bag");
  STRATA_DATA_OR_SKIP(cdepth, "rosbag/ros1/spot_image_transport_compressedDepth.bag");
  std::vector<rosmsg::Schema> schemas;
  schemas.reserve(64);
  const std::string depth_topic = "/spot/depth/frontleft/image";
  const auto raw_depth = Messages(raw, depth_topic, &schemas);
  const auto png_depth = Messages(compressed, depth_topic + "/compressed", &schemas);
  const auto cd_depth = Messages(cdepth, depth_topic + "/compressedDepth", &schemas);
  ASSERT_EQ(raw_depth.size(), 1u);
  ASSERT_EQ(png_depth.size(), 1u);
  ASSERT_EQ(cd_depth.size(), 1u);
  const cv::Mat d0 = rosmsg::ImageToDepth(rosmsg::ToImage(raw_depth[0], "raw"), "raw");
  const cv::Mat d1 =
      rosmsg::CompressedToDepth(rosmsg::ToCompressedImage(png_depth[0], "png"), "png");
  const cv::Mat d2 = rosmsg::CompressedToDepth(rosmsg::ToCompressedImage(cd_depth[0], "cd"), "cd");
  ASSERT_EQ(d0.size(), cv::Size(424, 240));
  ASSERT_EQ(d1.size(), d0.size());
  ASSERT_EQ(d2.size(), d0.size());
  EXPECT_EQ(cv::countNonZero(d0 != d1), 0);  // bit for bit
  EXPECT_EQ(cv::countNonZero(d0 != d2), 0);
  EXPECT_GT(cv::countNonZero(d0), 1000);  // a real depth picture, not an empty one
  for (const char* camera : {"/spot/camera/frontleft/image", "/spot/camera/hand_color/image",
                             "/spot/camera/hand_mono/image"}) {
    const auto r = Messages(raw, camera, &schemas);
    const auto c = Messages(compressed, std::string(camera) + "/compressed", &schemas);
    ASSERT_EQ(r.size(), 1u);
    ASSERT_EQ(c.size(), 1u);
    const cv::Mat a = rosmsg::ImageToColor(rosmsg::ToImage(r[0], camera), camera);
    const cv::Mat b = rosmsg::CompressedToColor(rosmsg::ToCompressedImage(c[0], camera), camera);
    ASSERT_EQ(a.size(), b.size());
    const double psnr = Psnr(a, b);
    std::printf("spot %s: %dx%d, JPEG PSNR %.2f dB against the raw frame\n", camera, a.cols, a.rows,
                psnr);
    EXPECT_GE(psnr, 30.0) << camera;
  }
}

// Imports each of `bags` (under `dir`) into `scratch` and expects them byte-identical: streams,
// images, ground truth, and the manifest but for its options and report (which name the topics,
// which differ between raw and compressed images), its inputs and its name (the file's).
void ExpectIdenticalImports(const std::function<fs::path(const std::string&)>& bag_path,
                            const std::vector<std::string>& bags, const std::string& opts,
                            const fs::path& scratch) {
  std::map<std::string, std::map<std::string, std::string>> logs;
  for (const std::string& bag : bags) {
    const fs::path out = scratch / bag;
    ImportOk(bag_path(bag), out, opts);
    logs[bag] = LogBytes(out);
    Json m = ParseJson(logs[bag].at("manifest.json"), out);
    m.erase("options");
    m.erase("report");
    m.erase("name");
    logs[bag]["manifest.json"] = m.dump(2);
  }
  const auto& first = logs.at(bags.front());
  for (const auto& [bag, files] : logs) {
    ASSERT_EQ(files.size(), first.size()) << bag;
    for (const auto& [name, bytes] : files) {
      ASSERT_TRUE(first.count(name)) << bag << ": " << name;
      EXPECT_TRUE(bytes == first.at(name)) << bag << ": " << name << " differs";
    }
  }
}

// The RGB-D frames of two logs: the same stamps, depth and (with `color`) colour pixels.
void ExpectSameFrames(const log::LogReader& ref, const log::LogReader& bag, bool color) {
  const auto ref_frames = ref.ReadRgbdIndex();
  const auto bag_frames = bag.ReadRgbdIndex();
  ASSERT_EQ(ref_frames.size(), bag_frames.size());
  for (size_t i = 0; i < ref_frames.size(); ++i) {
    EXPECT_EQ(ref_frames[i].stamp, bag_frames[i].stamp);
    const cv::Mat a = ref.LoadDepth(ref_frames[i]), b = bag.LoadDepth(bag_frames[i]);
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(cv::countNonZero(a != b), 0) << "frame " << i;
    if (!color) continue;
    cv::Mat diff;
    cv::absdiff(ref.LoadColor(ref_frames[i]), bag.LoadColor(bag_frames[i]), diff);
    EXPECT_EQ(cv::countNonZero(diff.reshape(1)), 0) << "frame " << i;
  }
}

TEST(BagImport, RgbdBagsOfThreeWritersImportToIdenticalLogs) {
  STRATA_DATA_OR_SKIP(folder, "tum_fr3_cabinet_kf");
  const std::string opts = "--depth-scale 5000 --groundtruth-frame world";
  const fs::path scratch = testing::ScratchDir();  // (each call empties it)
  ExpectIdenticalImports([&](const std::string& b) { return testing::CabinetBag(folder, b); },
                         {"zstd.mcap", "compressed.bag", "lz4.mcap", "rosbag2", "raw.bag"}, opts,
                         scratch);
  for (const char* bag : {"compressed.bag", "raw.bag"}) {
    const log::LogReader log(scratch / bag);
    EXPECT_EQ(log.ReadRgbdIndex().size(), 29u) << bag;
    EXPECT_EQ(log.ReadGroundTruth().size(), 29u) << bag;
  }
  // Against the folder's own import: the same pixels, stamps, intrinsics and ground truth.
  const fs::path ref_dir = scratch / "folder";
  const testing::CommandResult r =
      RunCommand(ShellQuoted(testing::ToolPath("import")) + " tum " + ShellQuoted(folder) +
                 " --out " + ShellQuoted(ref_dir) + " 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const log::LogReader ref(ref_dir);
  const log::LogReader bag(scratch / "zstd.mcap");
  ExpectSameFrames(ref, bag, true);
  const log::CameraCalibration& a = *ref.info().camera;
  const log::CameraCalibration& b = *bag.info().camera;
  EXPECT_EQ(a.fx, b.fx);
  EXPECT_EQ(a.cy, b.cy);
  EXPECT_EQ(a.depth_scale, b.depth_scale);
  const auto ta = ref.ReadGroundTruth();
  const auto tb = bag.ReadGroundTruth();
  ASSERT_EQ(ta.size(), tb.size());
  for (size_t i = 0; i < ta.size(); ++i) {
    EXPECT_NEAR((ta[i].pose.translation() - tb[i].pose.translation()).norm(), 0.0, 1e-9);
    EXPECT_NEAR(Eigen::AngleAxisd(ta[i].pose.linear().transpose() * tb[i].pose.linear()).angle(),
                0.0, 1e-9);
  }
}

// The simulated ward (laser, odometry, RGB-D, ground truth) as a ROS 1 bag with raw Image, one
// with CompressedImage (python3-rosbag), two MCAP files (zstd, lz4 chunks: @mcap/core) and a
// rosbag2 folder (sqlite3, the same CDR bytes): five identical imports, each the folder's log.
TEST(BagImport, WardBagsOfThreeWritersImportToTheFolderLog) {
  const fs::path& folder = testing::WardLog();
  const fs::path scratch = testing::ScratchDir();
  ExpectIdenticalImports(testing::WardBag,
                         {"zstd.mcap", "raw.bag", "compressed.bag", "lz4.mcap", "rosbag2"},
                         testing::WardImportOptions(), scratch);
  const log::LogReader ref(folder);
  const log::LogReader bag(scratch / "raw.bag");
  // The streams: the odometry's numbers, scans.bin byte for byte, the frames pixel for pixel.
  const auto odom_a = ref.ReadOdometry(), odom_b = bag.ReadOdometry();
  ASSERT_EQ(odom_a.size(), odom_b.size());
  for (size_t i = 0; i < odom_a.size(); ++i) {
    EXPECT_EQ(odom_a[i].stamp, odom_b[i].stamp);
    EXPECT_EQ(odom_a[i].odom_from_base.x, odom_b[i].odom_from_base.x);
    EXPECT_EQ(odom_a[i].odom_from_base.y, odom_b[i].odom_from_base.y);
    EXPECT_EQ(odom_a[i].odom_from_base.yaw, odom_b[i].odom_from_base.yaw);
  }
  EXPECT_EQ(Sha256OfFile(folder / "scans.bin"), Sha256OfFile(scratch / "raw.bag/scans.bin"));
  EXPECT_EQ(bag.ReadScans().size(), 70u);
  ExpectSameFrames(ref, bag, true);
  EXPECT_EQ(bag.ReadRgbdIndex().size(), 35u);
  // The calibration: the laser and camera mounts from /tf_static, the LaserScan's fields, the
  // CameraInfo's intrinsics, the options' depth limit and object database.
  const Json ca = ReadJsonFile(folder / "manifest.json")["calibration"];
  const Json cb = ReadJsonFile(scratch / "raw.bag/manifest.json")["calibration"];
  EXPECT_EQ(ca, cb) << ca.dump(1) << "\n" << cb.dump(1);
  EXPECT_EQ(bag.info().object_database, "objects");
  for (const auto& e : fs::recursive_directory_iterator(folder / "objects")) {
    if (!e.is_regular_file()) continue;
    const fs::path copy =
        scratch / "raw.bag/objects" / e.path().lexically_relative(folder / "objects");
    EXPECT_EQ(Sha256OfFile(e.path()), Sha256OfFile(copy)) << copy;
  }
  // The ground truth (/tf map -> base_link at 50 Hz, every pose of the folder's): the folder's,
  // pose for pose.
  const auto truth = ref.ReadGroundTruth();
  const auto imported = bag.ReadGroundTruth();
  ASSERT_EQ(imported.size(), truth.size());
  EXPECT_GT(imported.size(), 300u);
  for (size_t i = 0; i < truth.size(); ++i) {
    EXPECT_EQ(imported[i].stamp, truth[i].stamp) << i;
    EXPECT_EQ(imported[i].pose.matrix(), truth[i].pose.matrix()) << i;
  }
  // --list names the RGB-D topics and the CameraInfo it would use.
  const testing::CommandResult list = Import(ShellQuoted(testing::WardBag("raw.bag")) + " --list");
  EXPECT_EQ(list.exit_code, 0) << list.output;
  EXPECT_CONTAINS(list.output, "colour:      /camera/rgb/image_color\n");
  EXPECT_CONTAINS(list.output, "depth:       /camera/depth/image\n");
  EXPECT_CONTAINS(list.output, "camera info: /camera/rgb/camera_info\n");
  // The MCAP cut in its middle: an error naming the file and offset, and no log.
  const std::string bytes = ReadFileText(testing::WardBag("zstd.mcap"));
  const fs::path cut = scratch / "cut.mcap";
  WriteFileAtomic(cut, bytes.substr(0, bytes.size() / 2));
  const testing::CommandResult r = Import(ShellQuoted(cut) + " " + testing::WardImportOptions() +
                                          " --out " + ShellQuoted(scratch / "cut-log"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_CONTAINS(r.output, cut.string() + ": offset ");
  EXPECT_FALSE(fs::exists(scratch / "cut-log"));
}

// 32FC1 depth in metres (python3-rosbag, float32 of mm / 1000; every hole written as NaN, +inf,
// -inf, 0, -1 m or 70 m) imports to the depth of its 16UC1 millimetre twin, pixel for pixel:
// exact from 1 mm to 65.535 m, and "no depth" (0) for each of the holes.
TEST(BagImport, Depth32fc1ImportsToTheDepthOfItsMillimetreTwin) {
  const fs::path scratch = testing::ScratchDir();
  const log::LogReader mm = ImportOk(testing::WardBag("twin16.bag"), scratch / "16");
  const log::LogReader metres = ImportOk(testing::WardBag("twin32.bag"), scratch / "32");
  EXPECT_EQ(mm.info().camera->depth_scale, 1000.0);
  EXPECT_EQ(metres.info().camera->depth_scale, 1000.0);
  ExpectSameFrames(mm, metres, false);
  const auto frames = metres.ReadRgbdIndex();
  ASSERT_EQ(frames.size(), 35u);
  int holes = 0;
  for (const auto& f : frames) {
    const cv::Mat d = metres.LoadDepth(f);
    EXPECT_EQ(d.at<uint16_t>(0, 0), 1);
    EXPECT_EQ(d.at<uint16_t>(0, 1), 12345);
    EXPECT_EQ(d.at<uint16_t>(0, 2), 65535);
    holes += static_cast<int>(d.total()) - cv::countNonZero(d);
  }
  std::printf("32FC1 twin: %zu frames, %d pixels without depth (NaN, inf, -inf, 0, -1, 70 m)\n",
              frames.size(), holes);
  EXPECT_GT(holes, 6 * 35);  // each kind of hole many times
}

// The bad bags, written once per process by python3-rosbag and sqlite3.
const fs::path& BadBags() {
  static const fs::path dir = [] {
    const fs::path d = testing::ProcessScratchDir("bad-bags");
    const testing::CommandResult r =
        RunCommand("/usr/bin/python3 " + ShellQuoted(Tools() / "write_bad_bags.py") + " " +
                   ShellQuoted(d) + " 2>&1");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return d;
  }();
  return dir;
}

// A failing import: the exit code, the message, and nothing at --out.
void ExpectFailure(const std::string& bag, const std::string& args, int code,
                   const std::string& message) {
  SCOPED_TRACE(bag + " " + message);
  const fs::path out = testing::ScratchDir() / ("out-" + bag);
  const testing::CommandResult r =
      Import(ShellQuoted(BadBags() / bag) + " " + args + " --out " + ShellQuoted(out));
  EXPECT_EQ(r.exit_code, code) << r.output;
  EXPECT_CONTAINS(r.output, message);
  EXPECT_FALSE(fs::exists(out));
  for (const auto& e : fs::directory_iterator(out.parent_path())) {
    EXPECT_EQ(e.path().filename().string().find(".partial"), std::string::npos) << e.path();
  }
}

TEST(BagImport, BadMessagesAreClearErrorsAndWriteNothing) {
  ExpectFailure("zero_scans.db3", "", 1, "topic /scan (sensor_msgs/LaserScan) has zero messages");
  ExpectFailure("bad_step.bag", "", 1,
                "topic /camera/rgb: image data is 18 bytes, expected step 10 x height 2 = 20");
  ExpectFailure("bad_step_32fc1.bag", "", 1,
                "topic /camera/depth: image step 6 is less than width 3 x 4 bytes");
  ExpectFailure("bad_size_32fc1.bag", "", 1,
                "topic /camera/depth: image data is 20 bytes, expected step 12 x height 2 = 24");
  ExpectFailure("md5_mismatch.bag", "", 1,
                "topic /scan: the definition of sensor_msgs/LaserScan has md5sum");
  ExpectFailure("disagreeing.bag", "", 1,
                "topic /scan: the definition of sensor_msgs/LaserScan disagrees with the "
                "standard one");
  ExpectFailure("two_scans.bag", "", 2,
                "several sensor_msgs/LaserScan topics: /front/scan (3 messages), /rear/scan (3 "
                "messages); choose one with --scan-topic");
  ExpectFailure("two_scans.bag", "--scan-topic /side/scan", 2,
                "--scan-topic /side/scan: no sensor_msgs/LaserScan topic of that name");
  ExpectFailure("jumping_stamps.bag", "", 1,
                "topic /scan: header stamp 100.000000 jumps forwards from 3.000000");
  // Under --unordered-stamps drop the far stamp goes, the rest is sorted, and both are reported.
  {
    const fs::path out = testing::ScratchDir() / "dropped";
    const log::LogReader log =
        ImportOk(BadBags() / "jumping_stamps.bag", out, "--unordered-stamps drop");
    std::vector<double> stamps;
    for (const log::LaserScan& s : log.ReadScans()) stamps.push_back(s.stamp);
    EXPECT_EQ(stamps, (std::vector<double>{1, 2, 3, 4, 5, 5.2, 5.5}));
    const Json m = ParseJson(ReadFileText(out / "manifest.json"), out);
    const Json& scans = m["report"]["streams"]["scans"];
    EXPECT_EQ(scans["reordered"], 1);
    ASSERT_EQ(scans["jumps"].size(), 2u);
    EXPECT_NE(scans["jumps"][0].get<std::string>().find("jumping_stamps.bag: offset "),
              std::string::npos);
  }
  // An object database without object folders, a negative depth limit.
  fs::create_directories(BadBags() / "no_objects");
  ExpectFailure(
      "two_scans.bag",
      "--scan-topic /rear/scan --object-database " + ShellQuoted(BadBags() / "no_objects"), 1,
      "no_objects: --object-database: not a folder of object folders (none inside)");
  ExpectFailure("two_scans.bag", "--scan-topic /rear/scan --depth-max -1", 2,
                "--depth-max must not be negative");
  // With the choice made, the same bag imports.
  const fs::path out = testing::ScratchDir() / "chosen";
  EXPECT_EQ(
      ImportOk(BadBags() / "two_scans.bag", out, "--scan-topic /rear/scan").ReadScans().size(), 3u);
}

}  // namespace
}  // namespace strata
