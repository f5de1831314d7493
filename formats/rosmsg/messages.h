#pragma once
// Typed views of the standard messages the importer uses, read from a decoded Value (decode.h)
// of either dialect (ROS 1 `time` or ROS 2 builtin_interfaces/Time stamps; CameraInfo's `K` or
// `k`). Each checks what a consumer relies on and throws Error naming `where` otherwise.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "formats/rosmsg/decode.h"

namespace strata::rosmsg {

struct Header {
  int64_t sec = 0;
  uint32_t nsec = 0;
  std::string frame_id;  // without a leading '/' (ROS 1 wrote "/laser" for "laser")
  // The double nearest to sec + nsec / 1e9 (60000000 ns is 0.06, not sec + 1e-9 * nsec =
  // 0.060000000000000005): stamps of relative time bases survive a bag round trip.
  double Seconds() const;
};

struct LaserScanMsg {
  Header header;
  float angle_min = 0, angle_max = 0, angle_increment = 0;
  float time_increment = 0, scan_time = 0;
  float range_min = 0, range_max = 0;
  std::vector<float> ranges;
  std::vector<float> intensities;  // empty or one per range
};

struct OdometryMsg {
  Header header;
  std::string child_frame_id;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // normalised
};

struct TransformStampedMsg {
  Header header;  // frame_id: the parent frame
  std::string child_frame_id;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();  // normalised
};

struct TfMsg {
  std::vector<TransformStampedMsg> transforms;
};

struct ImageMsg {
  Header header;
  uint32_t height = 0, width = 0;
  std::string encoding;
  bool is_bigendian = false;
  uint32_t step = 0;
  std::string data;
};

struct CompressedImageMsg {
  Header header;
  std::string format;
  std::string data;
};

struct CameraInfoMsg {
  Header header;
  uint32_t height = 0, width = 0;
  std::string distortion_model;
  std::vector<double> d;
  std::array<double, 9> k{};
};

// A frame name as tf2 uses it: without a leading '/'.
std::string FrameName(const std::string& frame);

LaserScanMsg ToLaserScan(const Value& v, const std::string& where);
OdometryMsg ToOdometry(const Value& v, const std::string& where);
TfMsg ToTf(const Value& v, const std::string& where);  // tf2_msgs/TFMessage and tf/tfMessage
ImageMsg ToImage(const Value& v, const std::string& where);
CompressedImageMsg ToCompressedImage(const Value& v, const std::string& where);
CameraInfoMsg ToCameraInfo(const Value& v, const std::string& where);

// Pictures. Colour comes out as 8-bit BGR; depth as CV_16UC1 in millimetres (16UC1 as stored,
// 32FC1 metres rounded to millimetres, NaN/inf/<= 0 as 0 = no measurement).
bool IsDepthEncoding(const std::string& encoding);                  // 16UC1, mono16, 32FC1
cv::Mat ImageToColor(const ImageMsg& m, const std::string& where);  // rgb8 bgr8 mono8 rgba8 bgra8
cv::Mat ImageToDepth(const ImageMsg& m, const std::string& where);  // 16UC1 mono16 32FC1
// jpeg/png (format "jpeg", "rgb8; jpeg compressed bgr8", "16UC1; png compressed") and
// compressedDepth ("16UC1; compressedDepth [png]": a 12-byte header, then a PNG).
bool IsDepthFormat(const std::string& format);
cv::Mat CompressedToColor(const CompressedImageMsg& m, const std::string& where);
cv::Mat CompressedToDepth(const CompressedImageMsg& m, const std::string& where);

}  // namespace strata::rosmsg
