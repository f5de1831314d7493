#include "formats/rosmsg/builtin.h"

#include <map>

#include "common/error.h"

namespace strata::rosmsg {
namespace {

// Fields as the packages' .msg files declare them (comments and constants left out: neither
// changes the wire format; constants would change the ROS 1 md5sum, and none of these has any).
const std::map<std::string, std::string, std::less<>>& Texts(Dialect dialect) {
  static const std::map<std::string, std::string, std::less<>> common = {
      {"geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z\n"},
      {"geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n"},
      {"geometry_msgs/Quaternion", "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n"},
      {"geometry_msgs/Pose",
       "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n"},
      {"geometry_msgs/PoseWithCovariance", "geometry_msgs/Pose pose\nfloat64[36] covariance\n"},
      {"geometry_msgs/Twist", "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n"},
      {"geometry_msgs/TwistWithCovariance", "geometry_msgs/Twist twist\nfloat64[36] covariance\n"},
      {"geometry_msgs/Transform",
       "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n"},
      {"geometry_msgs/TransformStamped",
       "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n"},
      {"nav_msgs/Odometry",
       "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\n"
       "geometry_msgs/TwistWithCovariance twist\n"},
      {"sensor_msgs/LaserScan",
       "std_msgs/Header header\nfloat32 angle_min\nfloat32 angle_max\nfloat32 angle_increment\n"
       "float32 time_increment\nfloat32 scan_time\nfloat32 range_min\nfloat32 range_max\n"
       "float32[] ranges\nfloat32[] intensities\n"},
      {"sensor_msgs/Image",
       "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\n"
       "uint8 is_bigendian\nuint32 step\nuint8[] data\n"},
      {"sensor_msgs/CompressedImage", "std_msgs/Header header\nstring format\nuint8[] data\n"},
      {"sensor_msgs/RegionOfInterest",
       "uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n"},
      {"tf2_msgs/TFMessage", "geometry_msgs/TransformStamped[] transforms\n"},
  };
  static const std::map<std::string, std::string, std::less<>> ros1 = [] {
    auto t = common;
    t["std_msgs/Header"] = "uint32 seq\ntime stamp\nstring frame_id\n";
    t["sensor_msgs/CameraInfo"] =
        "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\n"
        "float64[] D\nfloat64[9] K\nfloat64[9] R\nfloat64[12] P\nuint32 binning_x\n"
        "uint32 binning_y\nsensor_msgs/RegionOfInterest roi\n";
    t["tf/tfMessage"] = "geometry_msgs/TransformStamped[] transforms\n";
    return t;
  }();
  static const std::map<std::string, std::string, std::less<>> ros2 = [] {
    auto t = common;
    t["builtin_interfaces/Time"] = "int32 sec\nuint32 nanosec\n";
    t["std_msgs/Header"] = "builtin_interfaces/Time stamp\nstring frame_id\n";
    t["sensor_msgs/CameraInfo"] =
        "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\n"
        "float64[] d\nfloat64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\n"
        "uint32 binning_y\nsensor_msgs/RegionOfInterest roi\n";
    return t;
  }();
  return dialect == Dialect::kRos1 ? ros1 : ros2;
}

}  // namespace

const char* BuiltinText(std::string_view type, Dialect dialect) {
  const auto& texts = Texts(dialect);
  const auto it = texts.find(NormaliseTypeName(type));
  return it == texts.end() ? nullptr : it->second.c_str();
}

Schema BuiltinSchema(std::string_view type, Dialect dialect) {
  const char* text = BuiltinText(type, dialect);
  if (text == nullptr) {
    throw Error("no built-in definition of " + std::string(type) +
                " (the file carries no message definitions)");
  }
  return ParseDefinition(type, text, dialect, "built-in definition");
}

void CheckAgainstBuiltin(const Schema& file_schema, const std::string& where) {
  if (BuiltinText(file_schema.root, file_schema.dialect) == nullptr) return;
  const Schema builtin = BuiltinSchema(file_schema.root, file_schema.dialect);
  if (file_schema.dialect == Dialect::kRos1) {
    const std::string got = Ros1Md5(file_schema);
    const std::string want = Ros1Md5(builtin);
    if (got != want) {
      throw Error(where + ": the definition of " + file_schema.root +
                  " disagrees with the standard one (md5sum " + got + ", expected " + want + ")");
    }
    return;
  }
  const std::string got = Layout(file_schema);
  const std::string want = Layout(builtin);
  if (got != want) {
    // Name the first line that differs.
    size_t i = 0;
    while (i < got.size() && i < want.size() && got[i] == want[i]) ++i;
    const size_t line_start = want.rfind('\n', i == 0 ? 0 : i - 1);
    const size_t from = line_start == std::string::npos ? 0 : line_start + 1;
    const std::string expected = want.substr(from, want.find('\n', from) - from);
    throw Error(where + ": the definition of " + file_schema.root +
                " disagrees with the standard one (layout differs at '" + expected + "')");
  }
}

}  // namespace strata::rosmsg
