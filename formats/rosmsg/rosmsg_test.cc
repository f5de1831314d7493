// formats/rosmsg on messages serialised by independent writers: Debian's genpy classes (ROS 1,
// tests/bag/write_ros1.py) and npm @foxglove/rosmsg2-serialization / @foxglove/cdr (ROS 2 CDR,
// little and big endian, tests/bag/write_cdr.mjs).
#include <cmath>
#include <map>

#include "common/error.h"
#include "common/file_io.h"
#include "formats/rosmsg/builtin.h"
#include "formats/rosmsg/decode.h"
#include "formats/rosmsg/definition.h"
#include "formats/rosmsg/messages.h"
#include "tests/support/testing.h"

namespace strata::rosmsg {
namespace {
namespace fs = std::filesystem;
using ::strata::testing::ErrorMessage;

const std::map<std::string, std::string> kTypes = {
    {"laserscan", "sensor_msgs/LaserScan"},
    {"odometry", "nav_msgs/Odometry"},
    {"image", "sensor_msgs/Image"},
    {"depth", "sensor_msgs/Image"},
    {"depth32", "sensor_msgs/Image"},
    {"depth32be", "sensor_msgs/Image"},
    {"compressedimage", "sensor_msgs/CompressedImage"},
    {"camerainfo", "sensor_msgs/CameraInfo"},
    {"tf", "tf2_msgs/TFMessage"},
};

// Runs a generator once per process into a scratch folder.
const fs::path& Generated(const std::string& which) {
  static std::map<std::string, fs::path> dirs;
  auto it = dirs.find(which);
  if (it != dirs.end()) return it->second;
  const fs::path dir = ::strata::testing::ProcessScratchDir(which);
  const fs::path tools = ::strata::testing::SourceDir() / "tests" / "bag";
  const std::string command =
      which == "ros1"
          ? "/usr/bin/python3 " + (tools / "write_ros1.py").string() + " " + dir.string()
          : "node " + (tools / "write_cdr.mjs").string() + " " + dir.string();
  const auto result = ::strata::testing::RunCommand(command);
  EXPECT_EQ(result.exit_code, 0) << command << "\n" << result.output;
  return dirs[which] = dir;
}

struct Sample {
  Schema schema;
  std::string bytes;
  std::string md5;
};

// Samples live for the whole process: a decoded Value points into its schema.
const Sample& Load(const std::string& which, const std::string& name) {
  static std::map<std::string, Sample> cache;
  const auto it = cache.find(which + "/" + name);
  if (it != cache.end()) return it->second;
  const fs::path dir = Generated(which);
  Sample& s = cache[which + "/" + name];
  const Dialect dialect = which == "ros1" ? Dialect::kRos1 : Dialect::kRos2;
  const std::string def_name = name == "odometry_be" ? "odometry" : name;
  s.schema =
      ParseDefinition(kTypes.at(def_name), ReadFileText(dir / (def_name + ".msg")), dialect, name);
  s.bytes = ReadFileText(dir / (name + (which == "ros1" ? ".ros1" : ".cdr")));
  if (which == "ros1") s.md5 = ReadFileText(dir / (name + ".md5"));
  return s;
}

Value DecodeSample(const std::string& which, const Sample& s) {
  return Decode(s.schema, s.bytes, which == "ros1" ? Encoding::kRos1 : Encoding::kCdr, "test");
}

TEST(Rosmsg, Ros1Md5OfFileAndBuiltinDefinitionsEqualsGenpys) {
  for (const auto& [name, type] : kTypes) {
    const Sample& s = Load("ros1", name);
    EXPECT_EQ(Ros1Md5(s.schema), s.md5) << name;
    EXPECT_EQ(Ros1Md5(BuiltinSchema(type, Dialect::kRos1)), s.md5) << name;
    EXPECT_NO_THROW(CheckAgainstBuiltin(s.schema, "/topic"));
  }
  // tf/tfMessage has the same fields as tf2_msgs/TFMessage, hence the same md5sum.
  EXPECT_EQ(Ros1Md5(BuiltinSchema("tf/tfMessage", Dialect::kRos1)),
            "94810edda583a504dfda3829e70d7eec");
}

TEST(Rosmsg, Ros2FileDefinitionsHaveTheBuiltinLayout) {
  for (const auto& [name, type] : kTypes) {
    if (name.rfind("depth", 0) == 0) continue;  // written by genpy only
    const Sample& s = Load("cdr", name);
    EXPECT_EQ(Layout(s.schema), Layout(BuiltinSchema(type, Dialect::kRos2))) << name;
  }
  // The rosbag2 form of a name is accepted.
  EXPECT_EQ(BuiltinSchema("sensor_msgs/msg/LaserScan", Dialect::kRos2).root,
            "sensor_msgs/LaserScan");
}

TEST(Rosmsg, DecodesGenpyLaserScanOdometryAndTf) {
  const LaserScanMsg scan = ToLaserScan(DecodeSample("ros1", Load("ros1", "laserscan")), "t");
  EXPECT_EQ(scan.header.sec, 1271193000);
  EXPECT_EQ(scan.header.nsec, 250000000u);
  EXPECT_EQ(scan.header.frame_id, "laser");  // the leading '/' of ROS 1 frames dropped
  EXPECT_FLOAT_EQ(scan.angle_min, -2.0862f);
  EXPECT_FLOAT_EQ(scan.range_max, 5.6f);
  ASSERT_EQ(scan.ranges.size(), 4u);
  EXPECT_TRUE(std::isinf(scan.ranges[1]));
  EXPECT_FLOAT_EQ(scan.ranges[2], 2.25f);
  EXPECT_TRUE(scan.intensities.empty());

  const OdometryMsg odom = ToOdometry(DecodeSample("ros1", Load("ros1", "odometry")), "t");
  EXPECT_EQ(odom.header.frame_id, "odom");
  EXPECT_EQ(odom.child_frame_id, "base_link");
  EXPECT_DOUBLE_EQ(odom.position.x(), 1.25);
  EXPECT_DOUBLE_EQ(odom.position.y(), -0.5);
  EXPECT_NEAR(odom.orientation.z(), std::sin(0.3), 1e-15);
  EXPECT_NEAR(odom.header.Seconds(), 1300000000.123456789, 1e-6);

  const TfMsg tf = ToTf(DecodeSample("ros1", Load("ros1", "tf")), "t");
  ASSERT_EQ(tf.transforms.size(), 2u);
  EXPECT_EQ(tf.transforms[1].header.frame_id, "base_link");
  EXPECT_EQ(tf.transforms[1].child_frame_id, "laser");
  EXPECT_DOUBLE_EQ(tf.transforms[1].translation.x(), -0.04);
  EXPECT_NEAR(tf.transforms[0].rotation.z(), std::sin(0.25), 1e-15);
}

TEST(Rosmsg, DecodesGenpyImagesAndCameraInfo) {
  const ImageMsg image = ToImage(DecodeSample("ros1", Load("ros1", "image")), "t");
  const cv::Mat bgr = ImageToColor(image, "t");
  ASSERT_EQ(bgr.cols, 3);
  ASSERT_EQ(bgr.rows, 2);
  EXPECT_EQ(bgr.at<cv::Vec3b>(0, 0), cv::Vec3b(3, 2, 1));  // rgb8 -> BGR
  EXPECT_EQ(bgr.at<cv::Vec3b>(1, 2), cv::Vec3b(18, 17, 16));
  const cv::Mat depth =
      ImageToDepth(ToImage(DecodeSample("ros1", Load("ros1", "depth")), "t"), "t");
  EXPECT_EQ(depth.at<uint16_t>(0, 0), 10000);
  EXPECT_EQ(depth.at<uint16_t>(0, 1), 255);

  const CameraInfoMsg info = ToCameraInfo(DecodeSample("ros1", Load("ros1", "camerainfo")), "t");
  EXPECT_EQ(info.width, 640u);
  EXPECT_EQ(info.distortion_model, "plumb_bob");
  ASSERT_EQ(info.d.size(), 5u);
  EXPECT_DOUBLE_EQ(info.d[1], -0.2);
  EXPECT_DOUBLE_EQ(info.k[2], 320.1);
  const CompressedImageMsg c =
      ToCompressedImage(DecodeSample("ros1", Load("ros1", "compressedimage")), "t");
  EXPECT_EQ(c.format, "jpeg");
  EXPECT_EQ(c.data.size(), 4u);
}

TEST(Rosmsg, DecodesFoxgloveCdrLittleAndBigEndian) {
  const LaserScanMsg scan = ToLaserScan(DecodeSample("cdr", Load("cdr", "laserscan")), "t");
  EXPECT_EQ(scan.header.sec, 1663967375);
  EXPECT_EQ(scan.header.nsec, 548411329u);
  EXPECT_EQ(scan.header.frame_id, "rplidar_link");
  EXPECT_FLOAT_EQ(scan.range_min, 0.15f);
  ASSERT_EQ(scan.intensities.size(), 4u);
  EXPECT_FLOAT_EQ(scan.intensities[2], 47.0f);
  EXPECT_TRUE(std::isinf(scan.ranges[1]));

  const OdometryMsg le = ToOdometry(DecodeSample("cdr", Load("cdr", "odometry")), "t");
  const OdometryMsg be = ToOdometry(DecodeSample("cdr", Load("cdr", "odometry_be")), "t");
  for (const OdometryMsg* o : {&le, &be}) {
    EXPECT_EQ(o->header.sec, 1663967376);
    EXPECT_EQ(o->header.nsec, 1000u);
    EXPECT_EQ(o->child_frame_id, "base_link");
    EXPECT_DOUBLE_EQ(o->position.x(), 1.25);
    EXPECT_DOUBLE_EQ(o->position.y(), -0.5);
    EXPECT_NEAR(o->orientation.w(), std::cos(0.3), 1e-15);
  }
  const Value v = DecodeSample("cdr", Load("cdr", "odometry"));
  EXPECT_DOUBLE_EQ(v["pose"]["covariance"].numbers[35], 17.5);
  EXPECT_DOUBLE_EQ(v["twist"]["twist"]["angular"]["z"].Number(), 0.1);

  const TfMsg tf = ToTf(DecodeSample("cdr", Load("cdr", "tf")), "t");
  ASSERT_EQ(tf.transforms.size(), 2u);
  EXPECT_EQ(tf.transforms[1].child_frame_id, "rplidar_link");
  EXPECT_DOUBLE_EQ(tf.transforms[1].translation.z(), 0.193);
  const CameraInfoMsg info = ToCameraInfo(DecodeSample("cdr", Load("cdr", "camerainfo")), "t");
  EXPECT_DOUBLE_EQ(info.k[4], 539.2);
  EXPECT_DOUBLE_EQ(info.d[4], 0.05);
  const cv::Mat bgr = ImageToColor(ToImage(DecodeSample("cdr", Load("cdr", "image")), "t"), "t");
  EXPECT_EQ(bgr.at<cv::Vec3b>(1, 0), cv::Vec3b(12, 11, 10));
}

TEST(Rosmsg, EveryTruncationIsAnErrorNamingTheByte) {
  for (const std::string which : {"ros1", "cdr"}) {
    for (const auto& [name, type] : kTypes) {
      if (which == "cdr" && name.rfind("depth", 0) == 0) continue;
      const Sample& s = Load(which, name);
      const Encoding e = which == "ros1" ? Encoding::kRos1 : Encoding::kCdr;
      EXPECT_NO_THROW(Decode(s.schema, s.bytes, e, "x"));
      for (size_t n = 0; n < s.bytes.size(); ++n) {
        const std::string message =
            ErrorMessage([&] { Decode(s.schema, s.bytes.substr(0, n), e, "bag: topic /t"); });
        EXPECT_NE(message.find("bag: topic /t: byte "), std::string::npos)
            << which << " " << name << " cut at " << n << ": " << message;
      }
      // A ROS 1 message followed by bytes its definition does not describe.
      if (e == Encoding::kRos1) {
        EXPECT_NE(ErrorMessage([&] { Decode(s.schema, s.bytes + "\x01", e, "x"); }).find("after"),
                  std::string::npos);
      }
    }
  }
}

TEST(Rosmsg, DefinitionThatDisagreesIsAnErrorNamingTheTopic) {
  const fs::path dir = Generated("ros1");
  std::string text = ReadFileText(dir / "laserscan.msg");
  const size_t at = text.find("float32 angle_min");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 7, "float64");
  const Schema wrong = ParseDefinition("sensor_msgs/LaserScan", text, Dialect::kRos1, "bag");
  EXPECT_NE(ErrorMessage([&] {
              CheckAgainstBuiltin(wrong, "bag.bag: topic /scan");
            }).find("bag.bag: topic /scan: the definition of sensor_msgs/LaserScan disagrees"),
            std::string::npos);

  std::string text2 = ReadFileText(Generated("cdr") / "odometry.msg");
  const size_t at2 = text2.find("string child_frame_id");
  ASSERT_NE(at2, std::string::npos);
  text2.erase(at2, 22);
  const Schema wrong2 = ParseDefinition("nav_msgs/msg/Odometry", text2, Dialect::kRos2, "bag");
  EXPECT_NE(ErrorMessage([&] {
              CheckAgainstBuiltin(wrong2, "topic /odom");
            }).find("topic /odom: the definition of nav_msgs/Odometry disagrees"),
            std::string::npos);
}

TEST(Rosmsg, BadDefinitionsAreErrorsNamingTheLine) {
  EXPECT_NE(ErrorMessage([] {
              ParseDefinition("a/B", "int32 x\nfloat33[ y\n", Dialect::kRos1, "f");
            }).find("line 2"),
            std::string::npos);
  EXPECT_NE(ErrorMessage([] {
              ParseDefinition("a/B", "a/B inner\n", Dialect::kRos1, "f");
            }).find("contains itself"),
            std::string::npos);
  EXPECT_NE(ErrorMessage([] {
              ParseDefinition("a/B", "a/C inner\n", Dialect::kRos1, "f");
            }).find("does not define it"),
            std::string::npos);
  // Constants and ROS 2 defaults and bounds parse; a string constant keeps its '#'.
  const Schema s = ParseDefinition(
      "a/B", "int32 X=3 # three\nstring S=a#b\nstring<=5 name \"x\"\nint32[<=4] v\n",
      Dialect::kRos2, "f");
  ASSERT_EQ(s.Root().constants.size(), 2u);
  EXPECT_EQ(s.Root().constants[0].value, "3");
  EXPECT_EQ(s.Root().constants[1].value, "a#b");
  ASSERT_EQ(s.Root().fields.size(), 2u);
  EXPECT_TRUE(s.Root().fields[1].is_array);
}

// genpy's 32FC1 metres, both byte orders: millimetres where 16-bit millimetres hold the depth
// (1 mm and 65.535 m exactly), 0 (no depth) for NaN, +inf, 0, a negative depth and 70 m.
TEST(Rosmsg, Depth32fc1MetresBecomeMillimetresAndNoDepth) {
  for (const char* name : {"depth32", "depth32be"}) {
    SCOPED_TRACE(name);
    const ImageMsg image = ToImage(DecodeSample("ros1", Load("ros1", name)), "t");
    EXPECT_EQ(image.is_bigendian, std::string(name) == "depth32be");
    const cv::Mat mm = ImageToDepth(image, "t");
    ASSERT_EQ(mm.type(), CV_16UC1);
    ASSERT_EQ(mm.size(), cv::Size(4, 2));
    const std::vector<uint16_t> want = {1500, 0, 0, 0, 0, 0, 1, 65535};
    for (int i = 0; i < 8; ++i) EXPECT_EQ(mm.at<uint16_t>(i / 4, i % 4), want[i]) << i;
  }
  // Every k / 1000 m as float32 comes back as k mm (k = 1..65535, then one 0).
  cv::Mat metres(2, 32768, CV_32FC1);
  for (int i = 0; i < 65536; ++i) {
    metres.at<float>(i / 32768, i % 32768) = i < 65535 ? static_cast<float>((i + 1) / 1000.0) : 0;
  }
  ImageMsg m;
  m.width = 32768;
  m.height = 2;
  m.encoding = "32FC1";
  m.step = 4 * 32768;
  m.data.assign(reinterpret_cast<const char*>(metres.data), 2 * m.step);
  const cv::Mat mm = ImageToDepth(m, "t");
  int wrong = 0;
  for (int i = 0; i < 65536; ++i) wrong += mm.at<uint16_t>(i / 32768, i % 32768) != (i + 1) % 65536;
  EXPECT_EQ(wrong, 0);
}

TEST(Rosmsg, HeaderStampIsTheNearestDouble) {
  EXPECT_EQ((Header{0, 60000000, ""}.Seconds()), 0.06);
  EXPECT_EQ((Header{9, 905000000, ""}.Seconds()), 9.905);
  EXPECT_EQ((Header{1300000000, 123456789, ""}.Seconds()), 1300000000.123456789);
  EXPECT_EQ((Header{-1, 500000000, ""}.Seconds()), -0.5);
  EXPECT_EQ((Header{0, 999999999, ""}.Seconds()), 0.999999999);
}

TEST(Rosmsg, ImageWhoseStepAndSizeDisagreeIsAnError) {
  const Sample& s = Load("ros1", "image");
  const Value v = DecodeSample("ros1", s);
  Value bad = v;
  for (size_t k = 0; k < bad.spec->fields.size(); ++k) {
    if (bad.spec->fields[k].name == "step") bad.items[k].u = 10;
  }
  EXPECT_NE(ErrorMessage([&] {
              ToImage(bad, "b.bag: topic /rgb");
            }).find("b.bag: topic /rgb: image data is 18 bytes, expected step 10 x height 2 = 20"),
            std::string::npos);
  // 32FC1: a step of 2 bytes a pixel (16-bit depth relabelled), and data short of step x height.
  ImageMsg depth = ToImage(DecodeSample("ros1", Load("ros1", "depth32")), "t");
  depth.step = 8;
  depth.data.resize(16);
  EXPECT_NE(ErrorMessage([&] {
              ImageToDepth(depth, "b.bag: topic /d");
            }).find("b.bag: topic /d: image step 8 is less than width 4 x 4 bytes"),
            std::string::npos);
  depth.step = 16;
  depth.data.resize(31);
  EXPECT_NE(ErrorMessage([&] {
              ImageToDepth(depth, "b.bag: topic /d");
            }).find("b.bag: topic /d: image data is 31 bytes, expected step 16 x height 2 = 32"),
            std::string::npos);
}

TEST(Rosmsg, CompressedImageOtherThanJpegOrPngIsRefused) {
  CompressedImageMsg m;
  m.format = "jpeg";
  m.data = std::string("II*\0", 4) + "not decoded";  // a TIFF header
  EXPECT_NE(ErrorMessage([&] {
              CompressedToColor(m, "b.bag: topic /c");
            }).find("b.bag: topic /c: CompressedImage (format 'jpeg') data is neither JPEG"),
            std::string::npos);
  m.format = "16UC1; compressedDepth";
  m.data = std::string(12, '\0') + "GIF89a";
  EXPECT_NE(ErrorMessage([&] { CompressedToDepth(m, "b.bag: topic /d"); }).find("neither JPEG"),
            std::string::npos);
}

}  // namespace
}  // namespace strata::rosmsg
