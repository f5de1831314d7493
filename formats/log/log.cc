#include "formats/log/log.h"

#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "common/binary.h"
#include "common/error.h"
#include "common/file_io.h"
#include "common/file_stream.h"
#include "common/manifest.h"
#include "common/text.h"
#include "common/version.h"

namespace strata::log {
namespace fs = std::filesystem;

namespace {

constexpr const char* kOdometryFile = "odometry.txt";
constexpr const char* kScansFile = "scans.bin";
constexpr const char* kRgbdIndexFile = "rgbd.txt";
constexpr const char* kGroundTruthFile = "groundtruth.tum";
constexpr const char* kOdometryHeader = "# strata.odometry";
constexpr const char* kRgbdHeader = "# strata.rgbd_index";
constexpr int kOdometryVersion = 1;
constexpr int kRgbdIndexVersion = 1;
constexpr const char* kScanKind = "SCAN";
constexpr uint8_t kScanMajor = 1;
constexpr uint16_t kScanMinor = 0;
// Sanity limits: a beam count or image size beyond these is corruption, not a sensor.
constexpr int64_t kMaxBeams = 1 << 16;
constexpr int64_t kMaxImageSide = 1 << 15;

std::string Format(const char* fmt, double a) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, fmt, a);
  return buffer;
}

// "# strata.<name> <version>" as the first line of a text stream.
void CheckTextHeader(const fs::path& file, std::string_view line, const char* header, int version) {
  const std::string_view h(header);
  const std::string name(h.substr(2));
  if (line.substr(0, h.size()) != h) {
    throw ErrorAtLine(file, 1,
                      "expected the format line '" + std::string(header) + " " +
                          std::to_string(version) + "', found " + text::Quote(line));
  }
  const auto fields = text::Fields(line.substr(h.size()));
  int64_t v = 0;
  if (fields.size() != 1 || !text::ParseInt64(fields[0], &v)) {
    throw ErrorAtLine(file, 1, "expected an integer version after '" + std::string(header) + "'");
  }
  if (v != version) {
    throw ErrorAtLine(file, 1,
                      name + " version " + std::to_string(v) +
                          " is not supported (this build reads version " + std::to_string(version) +
                          ")");
  }
}

void CheckStampOrder(const fs::path& file, int64_t line, double previous, double stamp,
                     bool have_previous) {
  if (have_previous && !(stamp > previous)) {
    throw ErrorAtLine(file, line,
                      "stamp " + Format("%.9f", stamp) + " is not after the previous stamp " +
                          Format("%.9f", previous) + " (stamps must strictly increase)");
  }
}

// Checks a relative path written in `file` at `line` stays inside `dir`.
fs::path InsidePath(const fs::path& dir, std::string_view relative, const fs::path& file,
                    int64_t line) {
  try {
    return ResolveInside(dir, std::string(relative), file);
  } catch (const Error&) {
    throw ErrorAtLine(file, line,
                      "image path " + text::Quote(relative) +
                          " must be relative and stay inside the log folder (no '..' escape)");
  }
}

Json PoseJson(const Pose2& p) { return {{"x", p.x}, {"y", p.y}, {"yaw", p.yaw}}; }

Json IsometryJson(const Eigen::Isometry3d& t) {
  const Eigen::Quaterniond q(t.rotation());
  return {{"translation", {t.translation().x(), t.translation().y(), t.translation().z()}},
          {"rotation_xyzw", {q.x(), q.y(), q.z(), q.w()}}};
}

double Number(const Json& j, const char* key, const fs::path& file, const std::string& where) {
  const double v = JsonNumber(j, key, file, where);
  if (!std::isfinite(v)) throw ErrorInFile(file, where + "/" + key + " must be finite");
  return v;
}

std::vector<double> NumberArray(const Json& j, const char* key, size_t n, const fs::path& file,
                                const std::string& where) {
  const Json& a = JsonArray(j, key, file, where);
  if (a.size() != n) {
    throw ErrorInFile(file, where + "/" + key + " must have " + std::to_string(n) + " numbers");
  }
  std::vector<double> v;
  for (const Json& x : a) {
    if (!x.is_number() || !std::isfinite(x.get<double>())) {
      throw ErrorInFile(file, where + "/" + key + " must hold finite numbers");
    }
    v.push_back(x.get<double>());
  }
  return v;
}

Eigen::Isometry3d IsometryFromJson(const Json& j, const fs::path& file, const std::string& where) {
  const auto t = NumberArray(j, "translation", 3, file, where);
  const auto q = NumberArray(j, "rotation_xyzw", 4, file, where);
  Eigen::Quaterniond quat(q[3], q[0], q[1], q[2]);
  const double norm = quat.norm();
  if (std::abs(norm - 1.0) > 1e-6) {
    throw ErrorInFile(file, where + "/rotation_xyzw must be a unit quaternion (norm " +
                                Format("%.9g", norm) + ")");
  }
  quat.normalize();
  Eigen::Isometry3d iso = Eigen::Isometry3d::Identity();
  iso.linear() = quat.toRotationMatrix();
  iso.translation() = Eigen::Vector3d(t[0], t[1], t[2]);
  return iso;
}

Json LaserJson(const LaserCalibration& l) {
  return {{"base_from_laser", PoseJson(l.base_from_laser)},
          {"mount_height_m", l.mount_height_m},
          {"beam_count", l.beam_count},
          {"angle_min_rad", l.angle_min_rad},
          {"angle_increment_rad", l.angle_increment_rad},
          {"range_min_m", l.range_min_m},
          {"range_max_m", l.range_max_m}};
}

LaserCalibration LaserFromJson(const Json& j, const fs::path& file) {
  const std::string w = "/calibration/laser";
  LaserCalibration l;
  const Json& p = JsonObject(j, "base_from_laser", file, w);
  l.base_from_laser = {Number(p, "x", file, w + "/base_from_laser"),
                       Number(p, "y", file, w + "/base_from_laser"),
                       Number(p, "yaw", file, w + "/base_from_laser")};
  l.mount_height_m = Number(j, "mount_height_m", file, w);
  const int64_t beams = JsonInteger(j, "beam_count", file, w);
  if (beams < 1 || beams > kMaxBeams) {
    throw ErrorInFile(file, w + "/beam_count " + std::to_string(beams) + " is outside 1.." +
                                std::to_string(kMaxBeams));
  }
  l.beam_count = static_cast<int>(beams);
  l.angle_min_rad = Number(j, "angle_min_rad", file, w);
  l.angle_increment_rad = Number(j, "angle_increment_rad", file, w);
  l.range_min_m = Number(j, "range_min_m", file, w);
  l.range_max_m = Number(j, "range_max_m", file, w);
  if (!(l.range_max_m > l.range_min_m) || l.range_min_m < 0) {
    throw ErrorInFile(file, w + ": expected 0 <= range_min_m < range_max_m");
  }
  return l;
}

Json CameraJson(const CameraCalibration& c) {
  return {{"width", c.width},
          {"height", c.height},
          {"fx", c.fx},
          {"fy", c.fy},
          {"cx", c.cx},
          {"cy", c.cy},
          {"depth_scale", c.depth_scale},
          {"depth_max_m", c.depth_max_m},
          {"base_from_camera", IsometryJson(c.base_from_camera)}};
}

CameraCalibration CameraFromJson(const Json& j, const fs::path& file) {
  const std::string w = "/calibration/camera";
  CameraCalibration c;
  const int64_t width = JsonInteger(j, "width", file, w);
  const int64_t height = JsonInteger(j, "height", file, w);
  if (width < 1 || height < 1 || width > kMaxImageSide || height > kMaxImageSide) {
    throw ErrorInFile(file, w + ": image size " + std::to_string(width) + "x" +
                                std::to_string(height) + " is outside 1.." +
                                std::to_string(kMaxImageSide));
  }
  c.width = static_cast<int>(width);
  c.height = static_cast<int>(height);
  c.fx = Number(j, "fx", file, w);
  c.fy = Number(j, "fy", file, w);
  c.cx = Number(j, "cx", file, w);
  c.cy = Number(j, "cy", file, w);
  c.depth_scale = Number(j, "depth_scale", file, w);
  c.depth_max_m = Number(j, "depth_max_m", file, w);
  if (!(c.fx > 0) || !(c.fy > 0) || !(c.depth_scale > 0) || c.depth_max_m < 0) {
    throw ErrorInFile(file, w + ": expected fx, fy, depth_scale > 0 and depth_max_m >= 0");
  }
  c.base_from_camera =
      IsometryFromJson(JsonObject(j, "base_from_camera", file, w), file, w + "/base_from_camera");
  return c;
}

bool Bool(const Json& j, const char* key, const fs::path& file, const std::string& where) {
  if (!j.contains(key) || !j.at(key).is_boolean()) {
    throw ErrorInFile(file, where + "/" + key + " must be true or false");
  }
  return j.at(key).get<bool>();
}

std::string OptionalString(const Json& j, const char* key, const fs::path& file) {
  return j.contains(key) ? JsonString(j, key, file) : std::string();
}

// Checks a stream file against the SHA-256 the manifest records for it.
void CheckDigest(const Manifest& m, const std::string& role, const fs::path& dir,
                 const fs::path& manifest_path) {
  const ManifestFile& f = m.File(role, manifest_path);
  const fs::path path = ResolveInside(dir, f.path, manifest_path);
  if (Sha256OfFile(path) != f.sha256) {
    throw ErrorInFile(path, "content does not match the SHA-256 recorded in " +
                                manifest_path.string() +
                                " (file changed after the log was written)");
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Reader

LogReader::LogReader(fs::path dir) : dir_(std::move(dir)), manifest_path_(dir_ / "manifest.json") {
  const Manifest m = ReadManifest(manifest_path_, kFormat, {kVersion});
  const Json& x = m.extra;
  const fs::path& f = manifest_path_;
  info_.name = OptionalString(x, "name", f);
  info_.source = OptionalString(x, "source", f);
  info_.time_base = OptionalString(x, "time_base", f);
  info_.odometry_source = OptionalString(x, "odometry_source", f);
  info_.object_database = OptionalString(x, "object_database", f);
  if (!info_.object_database.empty()) ResolveInside(dir_, info_.object_database, f);
  const Json& sensors = JsonObject(x, "sensors", f);
  info_.has_odometry = Bool(sensors, "odometry", f, "/sensors");
  const bool laser = Bool(sensors, "laser", f, "/sensors");
  const bool rgbd = Bool(sensors, "rgbd", f, "/sensors");
  info_.has_ground_truth = Bool(sensors, "ground_truth", f, "/sensors");
  const Json& calibration = JsonObject(x, "calibration", f);
  if (laser) info_.laser = LaserFromJson(JsonObject(calibration, "laser", f, "/calibration"), f);
  if (rgbd) {
    info_.camera = CameraFromJson(JsonObject(calibration, "camera", f, "/calibration"), f);
  }
  // Every stream the sensors announce must be listed with its file, and exist.
  auto require = [&](bool present, const char* role) {
    if (!present) return;
    const ManifestFile& file = m.File(role, f);
    const fs::path path = ResolveInside(dir_, file.path, f);
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) {
      throw ErrorInFile(f, std::string("the ") + role + " file '" + file.path + "' is missing");
    }
  };
  require(info_.has_odometry, "odometry");
  require(laser, "scans");
  require(rgbd, "rgbd_index");
  require(info_.has_ground_truth, "groundtruth");
}

std::vector<OdometrySample> LogReader::ReadOdometry() const {
  if (!info_.has_odometry) throw ErrorInFile(manifest_path_, "the log has no odometry");
  const Manifest m = ReadManifest(manifest_path_, kFormat, {kVersion});
  const fs::path file =
      ResolveInside(dir_, m.File("odometry", manifest_path_).path, manifest_path_);
  const std::string content = ReadFileText(file);
  text::Lines lines(content);
  std::string_view line;
  if (!lines.Next(&line)) throw ErrorAtLine(file, 1, "empty file, expected the format line");
  CheckTextHeader(file, line, kOdometryHeader, kOdometryVersion);
  std::vector<OdometrySample> samples;
  while (lines.Next(&line)) {
    if (text::IsBlank(line) || line.front() == '#') continue;
    const auto fields = text::Fields(line);
    const int64_t n = lines.number();
    if (fields.size() != 4) {
      throw ErrorAtLine(
          file, n, "expected 4 fields 'stamp x y yaw', found " + std::to_string(fields.size()));
    }
    OdometrySample s;
    s.stamp = text::FiniteNumber(file, n, fields[0], "stamp");
    s.odom_from_base.x = text::FiniteNumber(file, n, fields[1], "x");
    s.odom_from_base.y = text::FiniteNumber(file, n, fields[2], "y");
    s.odom_from_base.yaw = text::FiniteNumber(file, n, fields[3], "yaw");
    CheckStampOrder(file, n, samples.empty() ? 0.0 : samples.back().stamp, s.stamp,
                    !samples.empty());
    samples.push_back(s);
  }
  CheckDigest(m, "odometry", dir_, manifest_path_);
  return samples;
}

std::vector<LaserScan> LogReader::ReadScans() const {
  if (!info_.laser) throw ErrorInFile(manifest_path_, "the log has no laser scans");
  const Manifest m = ReadManifest(manifest_path_, kFormat, {kVersion});
  const fs::path file = ResolveInside(dir_, m.File("scans", manifest_path_).path, manifest_path_);
  const BinaryFile binary = ReadBinaryFile(file, kScanKind, kScanMajor);
  ByteReader r = binary.Payload();
  const uint64_t beams_at = r.offset();
  const uint32_t beams = r.U32("beam count");
  if (beams != static_cast<uint32_t>(info_.laser->beam_count)) {
    throw ErrorAtOffset(file, beams_at,
                        "beam count " + std::to_string(beams) + " differs from the manifest's " +
                            std::to_string(info_.laser->beam_count));
  }
  const uint64_t count = r.Count("scan count", 8 + 4 * uint64_t{beams});
  std::vector<LaserScan> scans;
  scans.reserve(count);
  for (uint64_t i = 0; i < count; ++i) {
    LaserScan scan;
    const uint64_t at = r.offset();
    scan.stamp = r.FiniteF64("scan stamp");
    if (!scans.empty() && !(scan.stamp > scans.back().stamp)) {
      throw ErrorAtOffset(file, at,
                          "scan " + std::to_string(i) + " stamp " + Format("%.9f", scan.stamp) +
                              " is not after the previous stamp " +
                              Format("%.9f", scans.back().stamp) +
                              " (stamps must strictly increase)");
    }
    scan.ranges.resize(beams);
    for (uint32_t b = 0; b < beams; ++b) {
      const uint64_t range_at = r.offset();
      const float v = r.F32("range");
      if (std::isnan(v) || v < 0) {
        throw ErrorAtOffset(file, range_at,
                            "scan " + std::to_string(i) + " beam " + std::to_string(b) +
                                ": range " + Format("%g", v) +
                                " is invalid (expected metres >= 0, or +inf for no return)");
      }
      scan.ranges[b] = v;
    }
    scans.push_back(std::move(scan));
  }
  if (r.remaining() != 0 && binary.header.minor == kScanMinor) {
    throw ErrorAtOffset(file, r.offset(),
                        std::to_string(r.remaining()) + " unexpected bytes after the last scan");
  }
  CheckDigest(m, "scans", dir_, manifest_path_);
  return scans;
}

std::vector<RgbdFrame> LogReader::ReadRgbdIndex() const {
  if (!info_.camera) throw ErrorInFile(manifest_path_, "the log has no RGB-D frames");
  const Manifest m = ReadManifest(manifest_path_, kFormat, {kVersion});
  const fs::path file =
      ResolveInside(dir_, m.File("rgbd_index", manifest_path_).path, manifest_path_);
  const std::string content = ReadFileText(file);
  text::Lines lines(content);
  std::string_view line;
  if (!lines.Next(&line)) throw ErrorAtLine(file, 1, "empty file, expected the format line");
  CheckTextHeader(file, line, kRgbdHeader, kRgbdIndexVersion);
  std::vector<RgbdFrame> frames;
  while (lines.Next(&line)) {
    if (text::IsBlank(line) || line.front() == '#') continue;
    const auto fields = text::Fields(line);
    const int64_t n = lines.number();
    if (fields.size() != 3) {
      throw ErrorAtLine(file, n,
                        "expected 3 fields 'stamp color_path depth_path', found " +
                            std::to_string(fields.size()));
    }
    RgbdFrame frame;
    frame.stamp = text::FiniteNumber(file, n, fields[0], "stamp");
    CheckStampOrder(file, n, frames.empty() ? 0.0 : frames.back().stamp, frame.stamp,
                    !frames.empty());
    frame.color_path = std::string(fields[1]);
    frame.depth_path = std::string(fields[2]);
    for (const std::string* p : {&frame.color_path, &frame.depth_path}) {
      const fs::path image = InsidePath(dir_, *p, file, n);
      std::error_code ec;
      if (!fs::is_regular_file(image, ec)) {
        throw ErrorAtLine(file, n, "image '" + *p + "' is missing");
      }
    }
    frames.push_back(std::move(frame));
  }
  CheckDigest(m, "rgbd_index", dir_, manifest_path_);
  return frames;
}

cv::Mat LogReader::LoadColor(const RgbdFrame& frame) const {
  const fs::path path = ResolveInside(dir_, frame.color_path, dir_ / kRgbdIndexFile);
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw ErrorInFile(path, "colour image is missing");
  cv::Mat image = cv::imread(path.string(), cv::IMREAD_COLOR);
  if (image.empty()) throw ErrorInFile(path, "cannot decode the colour image");
  if (info_.camera && (image.cols != info_.camera->width || image.rows != info_.camera->height)) {
    throw ErrorInFile(path, "colour image is " + std::to_string(image.cols) + "x" +
                                std::to_string(image.rows) + ", expected " +
                                std::to_string(info_.camera->width) + "x" +
                                std::to_string(info_.camera->height));
  }
  return image;
}

cv::Mat LogReader::LoadDepth(const RgbdFrame& frame) const {
  const fs::path path = ResolveInside(dir_, frame.depth_path, dir_ / kRgbdIndexFile);
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw ErrorInFile(path, "depth image is missing");
  cv::Mat image = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  if (image.empty()) throw ErrorInFile(path, "cannot decode the depth image");
  if (image.type() != CV_16UC1) {
    throw ErrorInFile(path, "depth image must be 16-bit single-channel (CV_16UC1), found " +
                                std::to_string(image.channels()) + " channel(s) of depth code " +
                                std::to_string(image.depth()));
  }
  if (info_.camera && (image.cols != info_.camera->width || image.rows != info_.camera->height)) {
    throw ErrorInFile(path, "depth image is " + std::to_string(image.cols) + "x" +
                                std::to_string(image.rows) + ", expected " +
                                std::to_string(info_.camera->width) + "x" +
                                std::to_string(info_.camera->height));
  }
  return image;
}

std::optional<fs::path> LogReader::GroundTruthPath() const {
  if (!info_.has_ground_truth) return std::nullopt;
  const Manifest m = ReadManifest(manifest_path_, kFormat, {kVersion});
  return ResolveInside(dir_, m.File("groundtruth", manifest_path_).path, manifest_path_);
}

// ---------------------------------------------------------------------------------------------
// Writer

LogWriter::LogWriter(fs::path dir, LogInfo info) : dir_(std::move(dir)), info_(std::move(info)) {
  EnsureWritableDirectory(dir_);
  // A folder being rewritten must not pass for a complete log while we write.
  std::error_code ec;
  fs::remove(dir_ / "manifest.json", ec);
  if (info_.laser) {
    const LaserCalibration& l = *info_.laser;
    if (l.beam_count < 1 || l.beam_count > kMaxBeams) {
      throw Error("LogWriter: laser beam_count " + std::to_string(l.beam_count) +
                  " is outside 1.." + std::to_string(kMaxBeams));
    }
  }
  if (info_.camera && (info_.camera->width < 1 || info_.camera->height < 1)) {
    throw Error("LogWriter: camera width and height must be positive");
  }
}

LogWriter::~LogWriter() = default;

void LogWriter::OpenOdometry() {
  if (odometry_file_) return;
  odometry_file_ = std::make_unique<AtomicFileStream>(dir_ / kOdometryFile);
  std::ostream& out = odometry_file_->out();
  out << kOdometryHeader << " " << kOdometryVersion << "\n";
  out << "# stamp_s x_m y_m yaw_rad (odom_from_base)\n";
}

// scans.bin: the binary header and u32 beams + u64 count, whose sizes Finish patches.
void LogWriter::OpenScans() {
  if (scans_file_) return;
  scans_file_ = std::make_unique<AtomicFileStream>(dir_ / kScansFile);
  BinaryHeader header;
  header.kind = kScanKind;
  header.major = kScanMajor;
  header.minor = kScanMinor;
  ByteWriter w;
  w.U32(static_cast<uint32_t>(info_.laser->beam_count));
  w.U64(0);
  const std::vector<uint8_t> bytes = EncodeBinaryFile(header, w.bytes());
  scans_file_->out().write(reinterpret_cast<const char*>(bytes.data()),
                           static_cast<std::streamsize>(bytes.size()));
}

void LogWriter::AddOdometry(const OdometrySample& s) {
  if (!std::isfinite(s.stamp) || !std::isfinite(s.odom_from_base.x) ||
      !std::isfinite(s.odom_from_base.y) || !std::isfinite(s.odom_from_base.yaw)) {
    throw Error("LogWriter: odometry sample at stamp " + Format("%.9f", s.stamp) +
                " is not finite");
  }
  if (odometry_count_ > 0 && !(s.stamp > last_odometry_stamp_)) {
    throw Error("LogWriter: odometry stamp " + Format("%.9f", s.stamp) +
                " is not after the previous " + Format("%.9f", last_odometry_stamp_));
  }
  OpenOdometry();
  char line[160];
  std::snprintf(line, sizeof line, " %.9f %.9f %.12f\n", s.odom_from_base.x, s.odom_from_base.y,
                s.odom_from_base.yaw);
  odometry_file_->out() << text::FormatStamp(s.stamp) << line;
  last_odometry_stamp_ = s.stamp;
  ++odometry_count_;
}

void LogWriter::AddScan(LaserScan scan) {
  if (!info_.laser) throw Error("LogWriter: a scan was added to a log without a laser");
  if (scan.ranges.size() != static_cast<size_t>(info_.laser->beam_count)) {
    throw Error("LogWriter: scan at stamp " + Format("%.9f", scan.stamp) + " has " +
                std::to_string(scan.ranges.size()) + " ranges, expected " +
                std::to_string(info_.laser->beam_count));
  }
  if (!std::isfinite(scan.stamp)) throw Error("LogWriter: scan stamp is not finite");
  if (scan_count_ > 0 && !(scan.stamp > last_scan_stamp_)) {
    throw Error("LogWriter: scan stamp " + Format("%.9f", scan.stamp) +
                " is not after the previous " + Format("%.9f", last_scan_stamp_));
  }
  for (float r : scan.ranges) {
    if (std::isnan(r) || r < 0) {
      throw Error("LogWriter: scan at stamp " + Format("%.9f", scan.stamp) +
                  " has an invalid range " + Format("%g", r));
    }
  }
  OpenScans();
  ByteWriter w;
  w.bytes().reserve(8 + 4 * scan.ranges.size());
  w.F64(scan.stamp);
  for (float r : scan.ranges) w.F32(r);
  scans_file_->out().write(reinterpret_cast<const char*>(w.bytes().data()),
                           static_cast<std::streamsize>(w.bytes().size()));
  last_scan_stamp_ = scan.stamp;
  ++scan_count_;
}

void LogWriter::AddRgbdFrame(double stamp, const cv::Mat& color_bgr, const cv::Mat& depth_u16) {
  if (!info_.camera) throw Error("LogWriter: an RGB-D frame was added to a log without a camera");
  if (color_bgr.type() != CV_8UC3) throw Error("LogWriter: colour image must be CV_8UC3 (BGR)");
  if (depth_u16.type() != CV_16UC1) throw Error("LogWriter: depth image must be CV_16UC1");
  for (const cv::Mat* m : {&color_bgr, &depth_u16}) {
    if (m->cols != info_.camera->width || m->rows != info_.camera->height) {
      throw Error("LogWriter: image is " + std::to_string(m->cols) + "x" + std::to_string(m->rows) +
                  ", the camera is " + std::to_string(info_.camera->width) + "x" +
                  std::to_string(info_.camera->height));
    }
  }
  char name[32];
  std::snprintf(name, sizeof name, "%06zu", frames_.size());
  RgbdFrame frame{stamp, std::string("rgbd/") + name + "-color.png",
                  std::string("rgbd/") + name + "-depth.png"};
  EnsureWritableDirectory(dir_ / "rgbd");
  const std::vector<int> params = {cv::IMWRITE_PNG_COMPRESSION, 3};
  WriteFileAtomicVia(dir_ / frame.color_path, [&](const fs::path& temp) {
    if (!cv::imwrite(temp.string(), color_bgr, params)) {
      throw Error("cannot write " + temp.string());
    }
  });
  WriteFileAtomicVia(dir_ / frame.depth_path, [&](const fs::path& temp) {
    if (!cv::imwrite(temp.string(), depth_u16, params)) {
      throw Error("cannot write " + temp.string());
    }
  });
  AddRgbdFrameFiles(frame);
}

void LogWriter::AddRgbdFrameFiles(const RgbdFrame& frame) {
  if (!info_.camera) throw Error("LogWriter: an RGB-D frame was added to a log without a camera");
  if (!std::isfinite(frame.stamp)) throw Error("LogWriter: frame stamp is not finite");
  if (!frames_.empty() && !(frame.stamp > frames_.back().stamp)) {
    throw Error("LogWriter: frame stamp " + Format("%.9f", frame.stamp) +
                " is not after the previous " + Format("%.9f", frames_.back().stamp));
  }
  const fs::path index = dir_ / kRgbdIndexFile;
  for (const std::string* p : {&frame.color_path, &frame.depth_path}) {
    if (p->find_first_of(" \t\r\n") != std::string::npos) {
      throw Error("LogWriter: image path '" + *p + "' contains whitespace");
    }
    const fs::path image = InsidePath(dir_, *p, index, static_cast<int64_t>(frames_.size()) + 2);
    std::error_code ec;
    if (!fs::is_regular_file(image, ec)) throw ErrorInFile(image, "image is missing");
  }
  frames_.push_back(frame);
}

trajectory::Trajectory LogReader::ReadGroundTruth() const {
  const std::optional<fs::path> path = GroundTruthPath();
  if (!path) return {};
  trajectory::Trajectory truth = trajectory::ReadTum(*path);
  const Manifest m = ReadManifest(manifest_path_, kFormat, {kVersion});
  CheckDigest(m, "groundtruth", dir_, manifest_path_);
  return truth;
}

void LogWriter::SetGroundTruth(const trajectory::Trajectory& truth) {
  WriteFileAtomic(dir_ / kGroundTruthFile, trajectory::FormatTum(truth));
  has_ground_truth_file_ = true;
}

void LogWriter::SetGroundTruthFile(const fs::path& tum_file) {
  const std::string content = ReadFileText(tum_file, uint64_t{1} << 30);
  trajectory::ParseTum(content, tum_file);  // refuse a malformed trajectory now
  WriteFileAtomic(dir_ / kGroundTruthFile, content);
  has_ground_truth_file_ = true;
}

void LogWriter::SetProvenance(const std::string& tool, const nlohmann::ordered_json& options) {
  tool_ = tool;
  options_ = options;
}

void LogWriter::AddInput(const fs::path& input, const std::string& role) {
  Manifest scratch;
  scratch.AddInput(dir_, input, role);
  const ManifestFile& f = scratch.inputs.front();
  inputs_.push_back({f.role, f.path, f.sha256});
}

void LogWriter::SetReport(const nlohmann::ordered_json& report) { report_ = report; }

void LogWriter::Finish() {
  if (finished_) throw Error("LogWriter: Finish() called twice");
  Manifest m;
  m.format = kFormat;
  m.version = kVersion;
  m.tool = tool_.empty() ? "strata" : tool_;
  m.tool_version = strata::kVersion;
  for (const Input& in : inputs_) m.inputs.push_back({in.role, in.path, in.sha256});
  m.options = options_.is_null() ? Json::object() : options_;
  m.units = {{"length", "m"}, {"angle", "rad"}, {"time", "s"}, {"range", "m (+inf: no return)"}};
  m.frames = {{"base", "robot base: x forward, y left, z up"},
              {"laser", "scan plane: beam angles counter-clockwise from x"},
              {"camera", "optical: z forward, x right, y down"},
              {"odom", "wheel odometry origin (odometry.txt is odom_from_base)"},
              {"map", "ground truth origin (groundtruth.tum is map_from_base)"}};

  const bool has_odometry = odometry_count_ > 0 || info_.has_odometry;
  if (has_odometry) {
    OpenOdometry();
    odometry_file_->Commit();
    m.AddFile(dir_, "odometry", kOdometryFile);
  }
  if (info_.laser) {
    OpenScans();
    const uint64_t beams = static_cast<uint64_t>(info_.laser->beam_count);
    const uint64_t payload_size = 12 + scan_count_ * (8 + 4 * beams);
    ByteWriter size, count;
    size.U64(payload_size);
    count.U64(scan_count_);
    scans_file_->Patch(24, size.bytes().data(), 8);  // BinaryHeader payload_size
    scans_file_->Patch(kBinaryHeaderSize + 4, count.bytes().data(), 8);
    scans_file_->Commit();
    m.AddFile(dir_, "scans", kScansFile);
  }
  if (info_.camera) {
    WriteFileAtomic(dir_ / kRgbdIndexFile, [&](std::ostream& out) {
      out << kRgbdHeader << " " << kRgbdIndexVersion << "\n";
      for (const RgbdFrame& f : frames_) {
        out << text::FormatStamp(f.stamp) << " " << f.color_path << " " << f.depth_path << "\n";
      }
    });
    m.AddFile(dir_, "rgbd_index", kRgbdIndexFile);
  }
  const bool has_ground_truth = has_ground_truth_file_;
  if (info_.has_ground_truth && !has_ground_truth) {
    throw Error("LogWriter: has_ground_truth is set but no ground-truth file was given");
  }
  if (has_ground_truth) m.AddFile(dir_, "groundtruth", kGroundTruthFile);

  Json& x = m.extra;
  x["name"] = info_.name;
  x["source"] = info_.source;
  if (!info_.time_base.empty()) x["time_base"] = info_.time_base;
  if (!info_.odometry_source.empty()) x["odometry_source"] = info_.odometry_source;
  x["sensors"] = {{"odometry", has_odometry},
                  {"laser", info_.laser.has_value()},
                  {"rgbd", info_.camera.has_value()},
                  {"ground_truth", has_ground_truth}};
  Json calibration = Json::object();
  if (info_.laser) calibration["laser"] = LaserJson(*info_.laser);
  if (info_.camera) calibration["camera"] = CameraJson(*info_.camera);
  x["calibration"] = calibration;
  x["counts"] = {
      {"odometry", odometry_count_}, {"scans", scan_count_}, {"rgbd_frames", frames_.size()}};
  if (!report_.is_null()) x["report"] = report_;
  if (!info_.object_database.empty()) {
    ResolveInside(dir_, info_.object_database, dir_ / "manifest.json");
    x["object_database"] = info_.object_database;
  }
  WriteManifest(dir_, m);
  finished_ = true;
}

std::string ResolveSensor(const std::string& requested, const LogInfo& info,
                          const std::filesystem::path& manifest) {
  if (requested == "laser") {
    if (!info.laser) throw ErrorInFile(manifest, "--sensor laser: the log has no laser scans");
    return requested;
  }
  if (requested == "visual") {
    if (!info.camera) throw ErrorInFile(manifest, "--sensor visual: the log has no RGB-D frames");
    return requested;
  }
  if (requested != "auto") {
    throw UsageError("--sensor must be laser, visual or auto, not '" + requested + "'");
  }
  if (info.laser) return "laser";
  if (info.camera) return "visual";
  throw ErrorInFile(manifest, "the log has neither laser scans nor RGB-D frames");
}

}  // namespace strata::log
