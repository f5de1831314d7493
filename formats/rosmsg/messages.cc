#include "formats/rosmsg/messages.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/error.h"

namespace strata::rosmsg {

// The decimal text of the stamp, read back by from_chars, which rounds correctly (sec comes from
// a u32 or i32 field, so sec x 1e9 fits in 64 bits).
double Header::Seconds() const {
  const int64_t ns = sec * 1000000000 + static_cast<int64_t>(nsec);
  const uint64_t a = ns < 0 ? 0 - static_cast<uint64_t>(ns) : static_cast<uint64_t>(ns);
  char text[40];
  const int n = std::snprintf(text, sizeof text, "%s%llu.%09llu", ns < 0 ? "-" : "",
                              static_cast<unsigned long long>(a / 1000000000),
                              static_cast<unsigned long long>(a % 1000000000));
  double s = 0;
  std::from_chars(text, text + n, s);
  return s;
}

namespace {

// Field access that turns a missing field into an error naming the message.
const Value& At(const Value& v, const char* name, const std::string& where) {
  try {
    return v[name];
  } catch (const Error& e) {
    throw Error(where + ": " + e.what());
  }
}

double Num(const Value& v, const char* name, const std::string& where) {
  const Value& f = At(v, name, where);
  if (f.kind == Value::Kind::kStruct || f.kind == Value::Kind::kList ||
      f.kind == Value::Kind::kString || f.kind == Value::Kind::kBytes ||
      f.kind == Value::Kind::kNumbers || f.kind == Value::Kind::kTime) {
    throw Error(where + ": field '" + name + "' is not a number");
  }
  return f.Number();
}

const std::string& Str(const Value& v, const char* name, const std::string& where) {
  const Value& f = At(v, name, where);
  if (f.kind != Value::Kind::kString && f.kind != Value::Kind::kBytes) {
    throw Error(where + ": field '" + name + "' is not a string");
  }
  return f.s;
}

std::vector<double> Numbers(const Value& v, const char* name, const std::string& where) {
  const Value& f = At(v, name, where);
  if (f.kind != Value::Kind::kNumbers) throw Error(where + ": field '" + name + "' is not numbers");
  return f.numbers;
}

Header ToHeader(const Value& v, const std::string& where) {
  const Value& h = At(v, "header", where);
  Header out;
  const Value& stamp = At(h, "stamp", where);
  if (stamp.kind == Value::Kind::kTime) {  // ROS 1 time
    out.sec = stamp.i;
    out.nsec = static_cast<uint32_t>(stamp.u);
  } else {  // builtin_interfaces/Time
    out.sec = static_cast<int64_t>(Num(stamp, "sec", where));
    const double ns = Num(stamp, "nanosec", where);
    out.nsec = static_cast<uint32_t>(ns);
  }
  if (out.nsec >= 1000000000u) {
    throw Error(where + ": header stamp nanoseconds " + std::to_string(out.nsec) +
                " not below 1e9");
  }
  out.frame_id = FrameName(Str(h, "frame_id", where));
  return out;
}

Eigen::Vector3d Vec3(const Value& v, const std::string& where) {
  return {Num(v, "x", where), Num(v, "y", where), Num(v, "z", where)};
}

Eigen::Quaterniond Quat(const Value& v, const std::string& where) {
  Eigen::Quaterniond q(Num(v, "w", where), Num(v, "x", where), Num(v, "y", where),
                       Num(v, "z", where));
  const double n = q.norm();
  if (!std::isfinite(n) || std::abs(n - 1.0) > 1e-3) {
    throw Error(where + ": quaternion of norm " + std::to_string(n) + " (expected a unit one)");
  }
  q.normalize();
  return q;
}

void CheckFinite(const Eigen::Vector3d& t, const std::string& where, const char* what) {
  if (!t.allFinite()) throw Error(where + ": " + what + " is not finite");
}

int Channels(const std::string& enc) {
  if (enc == "rgb8" || enc == "bgr8") return 3;
  if (enc == "rgba8" || enc == "bgra8") return 4;
  if (enc == "mono8" || enc == "8UC1") return 1;
  return 0;
}

int BytesPerPixel(const std::string& enc) {
  if (const int c = Channels(enc)) return c;
  if (enc == "16UC1" || enc == "mono16") return 2;
  if (enc == "32FC1") return 4;
  return 0;
}

void CheckImageSize(const ImageMsg& m, const std::string& where) {
  const int bpp = BytesPerPixel(m.encoding);
  if (bpp == 0) {
    throw Error(where + ": image encoding '" + m.encoding +
                "' is not supported (rgb8, bgr8, rgba8, bgra8, mono8, 16UC1, mono16, 32FC1)");
  }
  if (m.width == 0 || m.height == 0 || m.width > 32768 || m.height > 32768) {
    throw Error(where + ": image size " + std::to_string(m.width) + "x" + std::to_string(m.height) +
                " (expected sides in 1..32768)");
  }
  const uint64_t row = static_cast<uint64_t>(m.width) * bpp;
  if (m.step < row) {
    throw Error(where + ": image step " + std::to_string(m.step) + " is less than width " +
                std::to_string(m.width) + " x " + std::to_string(bpp) + " bytes");
  }
  if (static_cast<uint64_t>(m.step) * m.height != m.data.size()) {
    throw Error(where + ": image data is " + std::to_string(m.data.size()) +
                " bytes, expected step " + std::to_string(m.step) + " x height " +
                std::to_string(m.height) + " = " +
                std::to_string(static_cast<uint64_t>(m.step) * m.height));
  }
}

// Metres to the nearest millimetre. NaN, infinities, 0 and negative values are "no depth" (0), as
// is a depth beyond 65.535 m, which 16-bit millimetres cannot hold (clamping it would invent a
// wall at 65.5 m). A float32 of k / 1000 m comes back as k mm exactly for every k in 1..65535.
cv::Mat MetresToMillimetres(const cv::Mat& metres) {
  cv::Mat mm(metres.size(), CV_16UC1);
  for (int y = 0; y < metres.rows; ++y) {
    for (int x = 0; x < metres.cols; ++x) {
      const float d = metres.at<float>(y, x);
      const double v = std::isfinite(d) && d > 0 ? std::round(d * 1000.0) : 0.0;
      mm.at<uint16_t>(y, x) = v <= 65535.0 ? static_cast<uint16_t>(v) : 0;
    }
  }
  return mm;
}

// Only JPEG and PNG are decoded: OpenCV's imdecode would also try every other codec it has
// (JPEG 2000, TIFF, ...) on untrusted bytes.
void CheckJpegOrPng(std::string_view data, const std::string& where, const std::string& format) {
  const bool jpeg = data.size() >= 3 && data.substr(0, 3) == "\xff\xd8\xff";
  const bool png = data.size() >= 8 && data.substr(0, 8) == "\x89PNG\r\n\x1a\n";
  if (!jpeg && !png) {
    throw Error(where + ": CompressedImage (format '" + format +
                "') data is neither JPEG (FF D8 FF) nor PNG (89 50 4E 47 0D 0A 1A 0A)");
  }
}

}  // namespace

std::string FrameName(const std::string& frame) {
  return !frame.empty() && frame[0] == '/' ? frame.substr(1) : frame;
}

LaserScanMsg ToLaserScan(const Value& v, const std::string& where) {
  LaserScanMsg m;
  m.header = ToHeader(v, where);
  m.angle_min = static_cast<float>(Num(v, "angle_min", where));
  m.angle_max = static_cast<float>(Num(v, "angle_max", where));
  m.angle_increment = static_cast<float>(Num(v, "angle_increment", where));
  m.time_increment = static_cast<float>(Num(v, "time_increment", where));
  m.scan_time = static_cast<float>(Num(v, "scan_time", where));
  m.range_min = static_cast<float>(Num(v, "range_min", where));
  m.range_max = static_cast<float>(Num(v, "range_max", where));
  for (double r : Numbers(v, "ranges", where)) m.ranges.push_back(static_cast<float>(r));
  for (double r : Numbers(v, "intensities", where)) m.intensities.push_back(static_cast<float>(r));
  if (!std::isfinite(m.angle_min) || !std::isfinite(m.angle_increment) ||
      m.angle_increment == 0.0f) {
    throw Error(where + ": LaserScan angle_min/angle_increment must be finite, increment non-zero");
  }
  if (!std::isfinite(m.range_min) || !std::isfinite(m.range_max) || m.range_min < 0 ||
      !(m.range_max > m.range_min)) {
    throw Error(where + ": LaserScan range_min " + std::to_string(m.range_min) + ", range_max " +
                std::to_string(m.range_max) + " (expected 0 <= min < max)");
  }
  if (m.ranges.empty() || m.ranges.size() > 65536) {
    throw Error(where + ": LaserScan has " + std::to_string(m.ranges.size()) +
                " ranges (expected 1..65536)");
  }
  if (!m.intensities.empty() && m.intensities.size() != m.ranges.size()) {
    throw Error(where + ": LaserScan has " + std::to_string(m.intensities.size()) +
                " intensities for " + std::to_string(m.ranges.size()) + " ranges");
  }
  return m;
}

OdometryMsg ToOdometry(const Value& v, const std::string& where) {
  OdometryMsg m;
  m.header = ToHeader(v, where);
  m.child_frame_id = FrameName(Str(v, "child_frame_id", where));
  const Value& pose = At(At(v, "pose", where), "pose", where);
  m.position = Vec3(At(pose, "position", where), where);
  CheckFinite(m.position, where, "Odometry position");
  m.orientation = Quat(At(pose, "orientation", where), where);
  return m;
}

TfMsg ToTf(const Value& v, const std::string& where) {
  TfMsg m;
  const Value& list = At(v, "transforms", where);
  if (list.kind != Value::Kind::kList) throw Error(where + ": 'transforms' is not a list");
  for (const Value& t : list.items) {
    TransformStampedMsg ts;
    ts.header = ToHeader(t, where);
    ts.child_frame_id = FrameName(Str(t, "child_frame_id", where));
    const Value& tr = At(t, "transform", where);
    ts.translation = Vec3(At(tr, "translation", where), where);
    CheckFinite(ts.translation, where, "transform translation");
    ts.rotation = Quat(At(tr, "rotation", where), where);
    m.transforms.push_back(std::move(ts));
  }
  return m;
}

ImageMsg ToImage(const Value& v, const std::string& where) {
  ImageMsg m;
  m.header = ToHeader(v, where);
  m.height = static_cast<uint32_t>(Num(v, "height", where));
  m.width = static_cast<uint32_t>(Num(v, "width", where));
  m.encoding = Str(v, "encoding", where);
  m.is_bigendian = Num(v, "is_bigendian", where) != 0;
  m.step = static_cast<uint32_t>(Num(v, "step", where));
  m.data = Str(v, "data", where);
  CheckImageSize(m, where);
  return m;
}

CompressedImageMsg ToCompressedImage(const Value& v, const std::string& where) {
  CompressedImageMsg m;
  m.header = ToHeader(v, where);
  m.format = Str(v, "format", where);
  m.data = Str(v, "data", where);
  if (m.data.empty()) throw Error(where + ": CompressedImage has no data");
  return m;
}

CameraInfoMsg ToCameraInfo(const Value& v, const std::string& where) {
  CameraInfoMsg m;
  m.header = ToHeader(v, where);
  m.height = static_cast<uint32_t>(Num(v, "height", where));
  m.width = static_cast<uint32_t>(Num(v, "width", where));
  m.distortion_model = Str(v, "distortion_model", where);
  const bool ros1 = v.spec != nullptr && !v.spec->fields.empty() && [&] {
    for (const Field& f : v.spec->fields) {
      if (f.name == "K") return true;
    }
    return false;
  }();
  m.d = Numbers(v, ros1 ? "D" : "d", where);
  const std::vector<double> k = Numbers(v, ros1 ? "K" : "k", where);
  if (k.size() != 9)
    throw Error(where + ": CameraInfo K has " + std::to_string(k.size()) + " values");
  std::copy(k.begin(), k.end(), m.k.begin());
  for (double x : k) {
    if (!std::isfinite(x)) throw Error(where + ": CameraInfo K is not finite");
  }
  if (!(m.k[0] > 0) || !(m.k[4] > 0)) {
    throw Error(where + ": CameraInfo K has fx " + std::to_string(m.k[0]) + ", fy " +
                std::to_string(m.k[4]) + " (expected > 0: an uncalibrated camera)");
  }
  // The length of D each model has (image_geometry's PinholeCameraModel).
  const std::string& model = m.distortion_model;
  const size_t want = model == "plumb_bob"             ? 5
                      : model == "rational_polynomial" ? 8
                      : model == "equidistant"         ? 4
                                                       : 0;
  if (want == 0 && !(model.empty() && m.d.empty())) {
    throw Error(where + ": CameraInfo distortion model '" + model +
                "' is not supported (plumb_bob, rational_polynomial, equidistant)");
  }
  if (want != 0 && m.d.size() != want) {
    throw Error(where + ": CameraInfo distortion model " + model + " has " +
                std::to_string(m.d.size()) + " coefficients in D, expected " +
                std::to_string(want));
  }
  return m;
}

bool IsDepthEncoding(const std::string& e) { return e == "16UC1" || e == "mono16" || e == "32FC1"; }

cv::Mat ImageToColor(const ImageMsg& m, const std::string& where) {
  CheckImageSize(m, where);
  const int c = Channels(m.encoding);
  if (c == 0) throw Error(where + ": image encoding '" + m.encoding + "' is not a colour one");
  const cv::Mat wrapped(static_cast<int>(m.height), static_cast<int>(m.width), CV_8UC(c),
                        const_cast<char*>(m.data.data()), m.step);
  cv::Mat bgr;
  if (m.encoding == "rgb8") {
    cv::cvtColor(wrapped, bgr, cv::COLOR_RGB2BGR);
  } else if (m.encoding == "rgba8") {
    cv::cvtColor(wrapped, bgr, cv::COLOR_RGBA2BGR);
  } else if (m.encoding == "bgra8") {
    cv::cvtColor(wrapped, bgr, cv::COLOR_BGRA2BGR);
  } else if (c == 1) {
    cv::cvtColor(wrapped, bgr, cv::COLOR_GRAY2BGR);
  } else {
    bgr = wrapped.clone();
  }
  return bgr;
}

cv::Mat ImageToDepth(const ImageMsg& m, const std::string& where) {
  CheckImageSize(m, where);
  if (!IsDepthEncoding(m.encoding)) {
    throw Error(where + ": image encoding '" + m.encoding + "' is not a depth one");
  }
  const int h = static_cast<int>(m.height), w = static_cast<int>(m.width);
  if (m.encoding == "32FC1") {
    cv::Mat metres(h, w, CV_32FC1);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const char* p = m.data.data() + static_cast<size_t>(y) * m.step + 4 * x;
        uint32_t u;
        std::memcpy(&u, p, 4);
        if (m.is_bigendian) u = __builtin_bswap32(u);
        float f;
        std::memcpy(&f, &u, 4);
        metres.at<float>(y, x) = f;
      }
    }
    return MetresToMillimetres(metres);
  }
  cv::Mat depth(h, w, CV_16UC1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const unsigned char* p = reinterpret_cast<const unsigned char*>(m.data.data()) +
                               static_cast<size_t>(y) * m.step + 2 * x;
      depth.at<uint16_t>(y, x) = m.is_bigendian ? static_cast<uint16_t>(p[0] << 8 | p[1])
                                                : static_cast<uint16_t>(p[1] << 8 | p[0]);
    }
  }
  return depth;
}

bool IsDepthFormat(const std::string& format) {
  return format.find("compressedDepth") != std::string::npos || format.rfind("16UC1", 0) == 0 ||
         format.rfind("32FC1", 0) == 0 || format.rfind("mono16", 0) == 0;
}

cv::Mat CompressedToColor(const CompressedImageMsg& m, const std::string& where) {
  if (IsDepthFormat(m.format)) {
    throw Error(where + ": CompressedImage format '" + m.format + "' is depth, not colour");
  }
  CheckJpegOrPng(m.data, where, m.format);
  const cv::Mat raw(1, static_cast<int>(m.data.size()), CV_8UC1, const_cast<char*>(m.data.data()));
  cv::Mat img = cv::imdecode(raw, cv::IMREAD_COLOR);
  if (img.empty()) {
    throw Error(where + ": CompressedImage (format '" + m.format +
                "') is not a JPEG or PNG image OpenCV can decode");
  }
  return img;
}

cv::Mat CompressedToDepth(const CompressedImageMsg& m, const std::string& where) {
  const bool compressed_depth = m.format.find("compressedDepth") != std::string::npos;
  std::string_view png = m.data;
  bool inverse = false;
  float quant_a = 0, quant_b = 0;
  if (compressed_depth) {
    if (m.format.find("rvl") != std::string::npos) {
      throw Error(where + ": compressedDepth RVL is not supported (png only)");
    }
    // compressed_depth_image_transport's ConfigHeader: int32 format, float32 depthParam[2].
    if (m.data.size() < 12) throw Error(where + ": compressedDepth data shorter than its header");
    std::memcpy(&quant_a, m.data.data() + 4, 4);
    std::memcpy(&quant_b, m.data.data() + 8, 4);
    png.remove_prefix(12);
    inverse = m.format.rfind("32FC1", 0) == 0;
  }
  CheckJpegOrPng(png, where, m.format);
  const cv::Mat raw(1, static_cast<int>(png.size()), CV_8UC1, const_cast<char*>(png.data()));
  cv::Mat img = cv::imdecode(raw, cv::IMREAD_UNCHANGED);
  if (img.empty()) {
    throw Error(where + ": CompressedImage (format '" + m.format + "') is not a PNG image");
  }
  if (img.type() != CV_16UC1) {
    throw Error(where + ": depth CompressedImage decodes to a " + std::to_string(img.channels()) +
                "-channel image of depth " + std::to_string(img.depth()) +
                ", expected 16-bit single channel");
  }
  if (!inverse) return img;
  // 32FC1 as quantised inverse depth: depth = a / (q - b); q = 0 means no measurement.
  cv::Mat metres(img.size(), CV_32FC1);
  for (int y = 0; y < img.rows; ++y) {
    for (int x = 0; x < img.cols; ++x) {
      const uint16_t q = img.at<uint16_t>(y, x);
      metres.at<float>(y, x) = q == 0 ? 0.0f : quant_a / (static_cast<float>(q) - quant_b);
    }
  }
  return MetresToMillimetres(metres);
}

}  // namespace strata::rosmsg
