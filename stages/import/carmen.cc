// CARMEN logs -> Strata log. Grammar of the messages read (CARMEN logger, one per line):
//
//   FLASER n r_1..r_n x y theta odom_x odom_y odom_theta ipc_timestamp ipc_hostname logger_ts
//   ROBOTLASER1 type start_angle fov resolution max_range accuracy remission_mode
//               n r_1..r_n m e_1..e_m laser_x laser_y laser_theta robot_x robot_y robot_theta
//               tv rv forward_safety_dist side_safety_dist turn_axis ipc_ts ipc_host logger_ts
//   RAWLASER1..4 type start_angle fov resolution max_range accuracy remission_mode
//               n r_1..r_n m e_1..e_m ipc_ts ipc_host logger_ts
//   ODOM x y theta tv rv accel ipc_timestamp ipc_hostname logger_timestamp
//   PARAM name value ipc_timestamp ipc_hostname logger_timestamp
//
// Lines starting with '#' are comments; other messages (NEFF, RLASER, SYNC, TRUEPOS, ...) are
// counted and skipped. See README.md for the choices (beam geometry, no return, corrected logs).
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <random>

#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "common/text.h"
#include "formats/log/log.h"
#include "formats/trajectory/tum.h"
#include "stages/import/import.h"
#include "stages/import/import_util.h"
#include "types/pose2.h"

namespace strata::import {
namespace fs = std::filesystem;

namespace {

constexpr uint64_t kMaxLogBytes = uint64_t{4} << 30;  // decompressed
constexpr int64_t kMaxBeams = 1 << 16;

struct Scan {
  int64_t line = 0;
  double stamp = 0;        // as recorded (before offset)
  std::string stamp_text;  // as written, for messages
  std::vector<float> ranges;
  Pose2 pose;                        // FLASER x y theta / ROBOTLASER1 robot pose
  Pose2 odom_pose;                   // FLASER odom_x odom_y odom_theta / ROBOTLASER1 robot pose
  Pose2 laser_pose;                  // ROBOTLASER1 laser pose
  std::optional<Pose2> odom_before;  // last ODOM since the previous scan
  std::optional<Pose2> reset_after;  // ODOM right after this scan with exactly its pose
  double largest_reading = 0;        // as written (double), and how often it occurs
  int64_t largest_repeats = 0;
};

struct Odom {
  int64_t line = 0;
  double stamp = 0;
  Pose2 pose;
  bool zero_velocities = false;
};

struct Geometry {
  int beams = 0;
  double angle_min = 0, increment = 0, max_range = 0;
  int64_t line = 0;
};

struct Parsed {
  std::vector<Scan> scans;
  std::vector<Odom> odometry;
  std::map<std::string, int64_t> counts;  // messages per name
  std::map<std::string, std::string> params;
  Geometry geometry;
  int64_t neff = 0;
};

// Reads a whole file through zlib: gzip files are decompressed, plain files read as they are.
std::string ReadMaybeGzip(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw ErrorInFile(path, "no such file");
  gzFile file = gzopen(path.c_str(), "rb");
  if (file == nullptr) throw ErrorInFile(path, "cannot open");
  std::string content;
  std::vector<char> buffer(1 << 20);
  while (true) {
    const int n = gzread(file, buffer.data(), static_cast<unsigned>(buffer.size()));
    if (n < 0) {
      int code = 0;
      const std::string message = gzerror(file, &code);
      gzclose(file);
      throw ErrorAtOffset(path, content.size(), "corrupt gzip data (" + message + ")");
    }
    if (n == 0) break;
    content.append(buffer.data(), static_cast<size_t>(n));
    if (content.size() > kMaxLogBytes) {
      gzclose(file);
      throw ErrorInFile(
          path, "larger than " + std::to_string(kMaxLogBytes >> 20) + " MiB once decompressed");
    }
  }
  const int close = gzclose(file);
  if (close != Z_OK) {
    throw ErrorAtOffset(
        path, content.size(),
        "truncated or corrupt gzip stream (zlib error " + std::to_string(close) + ")");
  }
  return content;
}

class LineParser {
 public:
  LineParser(const fs::path& file, int64_t line, const std::vector<std::string_view>& fields)
      : file_(file), line_(line), fields_(fields) {}

  [[noreturn]] void Fail(const std::string& what) const {
    throw ErrorAtLine(file_, line_, std::string(fields_[0]) + ": " + what);
  }
  void NeedFields(size_t n, const std::string& layout) const {
    if (fields_.size() < n) {
      Fail("expected " + std::to_string(n) + " fields (" + layout + "), found " +
           std::to_string(fields_.size()) + " (truncated line?)");
    }
  }
  void ExactFields(size_t n, const std::string& layout) const {
    if (fields_.size() != n) {
      Fail("expected " + std::to_string(n) + " fields (" + layout + "), found " +
           std::to_string(fields_.size()) + (fields_.size() < n ? " (truncated line?)" : ""));
    }
  }
  double Number(size_t i, const char* what) const {
    double v = 0;
    if (!text::ParseDouble(fields_[i], &v)) {
      Fail(std::string("expected a number for ") + what + " (field " + std::to_string(i + 1) +
           "), found " + text::Quote(fields_[i]));
    }
    if (!std::isfinite(v)) {
      Fail(std::string(what) + " (field " + std::to_string(i + 1) + ") is " +
           text::Quote(fields_[i]) + ", expected a finite number");
    }
    return v;
  }
  int64_t Count(size_t i, const char* what, int64_t max) const {
    int64_t v = 0;
    if (!text::ParseInt64(fields_[i], &v) || v < 0 || v > max) {
      Fail(std::string("expected a count 0..") + std::to_string(max) + " for " + what + ", found " +
           text::Quote(fields_[i]));
    }
    return v;
  }
  std::vector<float> Ranges(size_t first, int64_t n, double* largest, int64_t* repeats) const {
    std::vector<float> ranges(static_cast<size_t>(n));
    *largest = 0;
    *repeats = 0;
    for (int64_t b = 0; b < n; ++b) {
      const double r = Number(first + b, "range");
      if (r < 0) Fail("range " + std::string(fields_[first + b]) + " is negative");
      ranges[b] = static_cast<float>(r);
      if (r > *largest) {
        *largest = r;
        *repeats = 0;
      }
      if (r == *largest) ++*repeats;
    }
    return ranges;
  }
  Pose2 Pose(size_t i, const char* what) const {
    return {Number(i, what), Number(i + 1, what), Number(i + 2, what)};
  }
  std::string_view Field(size_t i) const { return fields_[i]; }

 private:
  const fs::path& file_;
  int64_t line_;
  const std::vector<std::string_view>& fields_;
};

std::string PickLaser(const std::string& requested, const std::map<std::string, int64_t>& counts,
                      const fs::path& file) {
  auto count = [&](const std::string& name) {
    const auto it = counts.find(name);
    return it == counts.end() ? int64_t{0} : it->second;
  };
  if (requested != "auto") {
    if (count(requested) == 0) {
      throw ErrorInFile(file, "has no " + requested + " messages (--laser " + requested + ")");
    }
    return requested;
  }
  for (const char* name :
       {"FLASER", "ROBOTLASER1", "RAWLASER1", "RAWLASER2", "RAWLASER3", "RAWLASER4"}) {
    if (count(name) > 0) return name;
  }
  throw ErrorInFile(file, "no laser messages (FLASER, ROBOTLASER1 or RAWLASER1-4) found");
}

// CARMEN's FLASER convention: n beams over 180 degrees starting at -90 degrees; an odd count
// includes both ends (181, 361: 180/(n-1) degrees apart), an even count does not (180, 360:
// 180/n degrees apart, the last beam at 90 - 180/n). Checked on the data: README.md.
Geometry FlaserGeometry(int beams) {
  Geometry g;
  g.beams = beams;
  g.angle_min = -std::numbers::pi / 2;
  g.increment = std::numbers::pi / (beams % 2 == 1 ? beams - 1 : beams);
  return g;
}

Parsed Parse(const fs::path& file, const std::string& content, const std::string& laser_request) {
  Parsed parsed;
  // First pass: count message names, so the laser message can be chosen before parsing.
  {
    text::Lines lines(content);
    std::string_view line;
    while (lines.Next(&line)) {
      const size_t start = line.find_first_not_of(" \t");
      if (start == std::string_view::npos || line[start] == '#') continue;
      const size_t end = line.find_first_of(" \t", start);
      ++parsed.counts[std::string(line.substr(start, end - start))];
    }
  }
  const std::string laser = PickLaser(laser_request, parsed.counts, file);
  const bool flaser = laser == "FLASER";
  const bool robotlaser = laser == "ROBOTLASER1";

  text::Lines lines(content);
  std::string_view line;
  std::optional<Pose2> odom_since_scan;
  bool previous_was_scan = false;
  while (lines.Next(&line)) {
    const int64_t n = lines.number();
    const auto fields = text::Fields(line);
    if (fields.empty() || fields[0].front() == '#') continue;
    const std::string_view name = fields[0];
    const LineParser p(file, n, fields);
    if (name == "ODOM") {
      p.NeedFields(8, "ODOM x y theta tv rv accel ipc_timestamp ...");
      Odom o;
      o.line = n;
      o.pose = p.Pose(1, "pose");
      o.zero_velocities = p.Number(4, "tv") == 0 && p.Number(5, "rv") == 0;
      o.stamp = p.Number(7, "ipc_timestamp");
      if (previous_was_scan && !parsed.scans.empty() && o.pose.x == parsed.scans.back().pose.x &&
          o.pose.y == parsed.scans.back().pose.y && o.pose.yaw == parsed.scans.back().pose.yaw) {
        parsed.scans.back().reset_after = o.pose;  // a corrected log's re-anchoring line
      } else {
        odom_since_scan = o.pose;
      }
      parsed.odometry.push_back(o);
      previous_was_scan = false;
      continue;
    }
    if (name == "PARAM") {
      if (fields.size() >= 3) parsed.params[std::string(fields[1])] = std::string(fields[2]);
      continue;
    }
    if (name == "NEFF") ++parsed.neff;
    if (name != laser) {
      if (name != "NEFF") previous_was_scan = false;
      continue;
    }
    Scan s;
    s.line = n;
    Geometry g;
    if (flaser) {
      p.NeedFields(2, "FLASER n ranges... x y theta odom_x odom_y odom_theta ipc_timestamp");
      const int64_t beams = p.Count(1, "the number of readings", kMaxBeams);
      if (beams == 0) p.Fail("a scan without readings");
      p.ExactFields(2 + beams + 9, "FLASER " + std::to_string(beams) + " ranges, x y theta " +
                                       "odom_x odom_y odom_theta ipc_timestamp ipc_hostname " +
                                       "logger_timestamp");
      s.ranges = p.Ranges(2, beams, &s.largest_reading, &s.largest_repeats);
      s.pose = p.Pose(2 + beams, "pose");
      s.odom_pose = p.Pose(5 + beams, "odometry pose");
      s.laser_pose = s.pose;
      s.stamp = p.Number(8 + beams, "ipc_timestamp");
      s.stamp_text = std::string(p.Field(8 + beams));
      g = FlaserGeometry(static_cast<int>(beams));
    } else {
      p.NeedFields(9,
                   laser + " type start_angle fov resolution max_range accuracy remission_mode n");
      const int64_t beams = p.Count(8, "the number of readings", kMaxBeams);
      if (beams == 0) p.Fail("a scan without readings");
      p.NeedFields(10 + beams, "the readings and the remission count");
      const int64_t remissions = p.Count(9 + beams, "the number of remissions", kMaxBeams);
      const size_t tail = 10 + beams + remissions;
      const size_t expected = tail + (robotlaser ? 14 : 3);
      p.ExactFields(expected, laser + " with " + std::to_string(beams) + " readings and " +
                                  std::to_string(remissions) + " remissions");
      g.beams = static_cast<int>(beams);
      g.angle_min = p.Number(2, "start_angle");
      g.increment = p.Number(4, "angular_resolution");
      g.max_range = p.Number(5, "maximum_range");
      if (!(g.increment > 0) || !(g.max_range > 0)) {
        p.Fail("expected a positive angular_resolution and maximum_range");
      }
      s.ranges = p.Ranges(9, beams, &s.largest_reading, &s.largest_repeats);
      if (robotlaser) {
        s.laser_pose = p.Pose(tail, "laser pose");
        s.pose = p.Pose(tail + 3, "robot pose");
        s.odom_pose = s.pose;
        s.stamp = p.Number(tail + 11, "ipc_timestamp");
        s.stamp_text = std::string(p.Field(tail + 11));
      } else {
        s.stamp = p.Number(tail, "ipc_timestamp");
        s.stamp_text = std::string(p.Field(tail));
      }
    }
    if (parsed.scans.empty()) {
      parsed.geometry = g;
      parsed.geometry.line = n;
    } else {
      const Geometry& first = parsed.geometry;
      if (g.beams != first.beams) {
        p.Fail(std::to_string(g.beams) + " readings, expected " + std::to_string(first.beams) +
               " like the first " + laser + " (line " + std::to_string(first.line) + ")");
      }
      if (std::abs(g.angle_min - first.angle_min) > 1e-9 ||
          std::abs(g.increment - first.increment) > 1e-9 ||
          std::abs(g.max_range - first.max_range) > 1e-9) {
        p.Fail("beam geometry (start_angle, resolution, max_range) differs from the first " +
               laser + " (line " + std::to_string(first.line) + ")");
      }
    }
    s.odom_before = odom_since_scan;
    odom_since_scan.reset();
    parsed.scans.push_back(std::move(s));
    previous_was_scan = true;
  }
  return parsed;
}

// Indices of the longest strictly increasing subsequence of `stamps` (earliest on ties).
std::vector<size_t> LongestIncreasing(const std::vector<double>& stamps) {
  std::vector<size_t> tails;  // index of the smallest tail of each length
  std::vector<size_t> parent(stamps.size(), SIZE_MAX);
  for (size_t i = 0; i < stamps.size(); ++i) {
    const auto it = std::lower_bound(tails.begin(), tails.end(), stamps[i],
                                     [&](size_t j, double v) { return stamps[j] < v; });
    if (it != tails.begin()) parent[i] = *(it - 1);
    if (it == tails.end()) {
      tails.push_back(i);
    } else {
      *it = i;
    }
  }
  std::vector<size_t> keep;
  for (size_t i = tails.empty() ? SIZE_MAX : tails.back(); i != SIZE_MAX; i = parent[i]) {
    keep.push_back(i);
  }
  std::reverse(keep.begin(), keep.end());
  return keep;
}

// Applies the unordered-stamps policy to a sequence; returns the indices kept.
std::vector<size_t> OrderedSubset(const std::vector<double>& stamps,
                                  const std::vector<int64_t>& lines, const std::string& policy,
                                  const fs::path& file, const char* what) {
  for (size_t i = 1; i < stamps.size(); ++i) {
    if (!(stamps[i] > stamps[i - 1]) && policy == "error") {
      char previous[64];
      std::snprintf(previous, sizeof previous, "%.6f", stamps[i - 1]);
      char current[64];
      std::snprintf(current, sizeof current, "%.6f", stamps[i]);
      throw ErrorAtLine(file, lines[i],
                        std::string(what) + " stamp " + current +
                            " is not after the previous one " + previous + " (line " +
                            std::to_string(lines[i - 1]) +
                            "): stamps must increase (--unordered-stamps drop keeps the longest "
                            "increasing run; --restamp PERIOD renumbers stamps that lost "
                            "precision)");
    }
  }
  if (policy == "error") {
    std::vector<size_t> all(stamps.size());
    for (size_t i = 0; i < all.size(); ++i) all[i] = i;
    return all;
  }
  return LongestIncreasing(stamps);
}

// A deterministic normal sample (Box-Muller on mt19937_64, whose output the standard fixes).
class Gaussian {
 public:
  explicit Gaussian(uint64_t seed) : engine_(seed) {}
  double operator()(double sigma) {
    const double u1 = (static_cast<double>(engine_() >> 11) + 1.0) * 0x1.0p-53;  // (0, 1]
    const double u2 = static_cast<double>(engine_() >> 11) * 0x1.0p-53;
    return sigma * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }

 private:
  std::mt19937_64 engine_;
};

Pose2 NoisyIncrement(const Pose2& d, const OdometryNoise& noise, Gaussian& gauss) {
  const double dist = std::hypot(d.x, d.y);
  const double turn = std::abs(d.yaw);
  const double sigma_t = noise.trans_per_m * dist;
  const double sigma_r = noise.rot_per_rad * turn + noise.rot_per_m * dist;
  Pose2 out;
  out.x = d.x * (1.0 + noise.scale_bias) + gauss(sigma_t);
  out.y = d.y * (1.0 + noise.scale_bias) + gauss(sigma_t);
  out.yaw = NormalizeAngle(d.yaw + noise.yaw_bias_per_m * dist + gauss(sigma_r));
  return out;
}

void CheckCarmenOptions(const CarmenOptions& o) {
  CheckChoice(o.corrected, {"auto", "yes", "no"}, "--corrected");
  CheckChoice(o.odometry, {"auto", "odom", "laser-pose", "increments", "synthetic"}, "--odometry");
  CheckChoice(o.unordered_stamps, {"error", "drop"}, "--unordered-stamps");
  CheckChoice(o.laser,
              {"auto", "FLASER", "ROBOTLASER1", "RAWLASER1", "RAWLASER2", "RAWLASER3", "RAWLASER4"},
              "--laser");
  if (o.restamp_period_s < 0 || !std::isfinite(o.restamp_period_s)) {
    throw UsageError("--restamp must be >= 0");
  }
  if (!std::isfinite(o.time_offset_s)) throw UsageError("--time-offset must be finite");
  if (o.max_range_m < 0) throw UsageError("--max-range must be >= 0");
}

// Corrected logs (GMapping output): NEFF lines, and each scan re-anchors the odometry.
struct Correction {
  size_t resets = 0;  // scans followed by an ODOM line with exactly their pose
  bool looks_corrected = false;
  bool corrected = false;  // after --corrected
};

Correction DetectCorrection(const Parsed& parsed, const std::string& request) {
  Correction c;
  for (const Scan& s : parsed.scans) c.resets += s.reset_after.has_value();
  c.looks_corrected = parsed.neff > 0 || c.resets * 10 >= parsed.scans.size() * 9;
  c.corrected = request == "yes" || (request == "auto" && c.looks_corrected);
  return c;
}

// The odometry mode, `auto` resolved; modes that cannot apply to this log are refused.
std::string OdometryMode(const CarmenOptions& o, const Parsed& parsed, const Correction& c,
                         const std::string& laser, const fs::path& file) {
  const std::vector<Scan>& scans = parsed.scans;
  const bool corrected = c.corrected;
  const bool restamp = o.restamp_period_s > 0;
  bool have_odom_pose = false;
  for (const Odom& od : parsed.odometry) {
    have_odom_pose |= od.pose.x != 0 || od.pose.y != 0 || od.pose.yaw != 0;
  }
  std::string mode = o.odometry;
  if (mode == "auto") {
    if (corrected) {
      mode = c.resets == scans.size() ? "increments" : "synthetic";
    } else {
      mode = have_odom_pose ? "odom" : "laser-pose";
    }
  }
  if (corrected && (mode == "odom" || mode == "laser-pose")) {
    throw UsageError("--odometry " + mode +
                     " would copy the corrected (ground-truth) poses of a corrected log; use "
                     "increments or synthetic");
  }
  if (!corrected && (mode == "increments" || mode == "synthetic")) {
    throw UsageError("--odometry " + mode + " needs a corrected log (ground truth); this log is " +
                     "raw (pass --corrected yes if it is corrected)");
  }
  if (mode == "odom" && restamp) {
    throw UsageError(
        "--restamp renumbers the scans only: it cannot be used with ODOM odometry "
        "(--odometry odom)");
  }
  if (mode == "laser-pose" && laser.rfind("RAWLASER", 0) == 0) {
    throw ErrorInFile(file, "RAWLASER messages carry no pose and the log has no ODOM lines");
  }
  if (mode == "increments" && c.resets != scans.size()) {
    throw ErrorInFile(file,
                      "--odometry increments needs every scan followed by its re-anchoring "
                      "ODOM line; " +
                          std::to_string(c.resets) + " of " + std::to_string(scans.size()) +
                          " are");
  }
  return mode;
}

// Odometry samples for every scan (modes tied to scans), chained over all parsed scans so a
// dropped scan does not break the chain; empty poses for the odom mode (its own stream).
struct ScanOdometry {
  std::vector<Pose2> poses;
  std::string source;  // the log's odometry_source
};

ScanOdometry OdometryOfScans(const std::string& mode, const std::vector<Scan>& scans,
                             const CarmenOptions& o, const std::string& laser) {
  ScanOdometry out;
  std::vector<Pose2>& scan_odometry = out.poses;
  scan_odometry.resize(scans.size());
  if (mode == "laser-pose") {
    for (size_t i = 0; i < scans.size(); ++i) scan_odometry[i] = scans[i].odom_pose;
    out.source = laser == "FLASER" ? "FLASER odometry pose fields (odom_x odom_y odom_theta)"
                                   : "ROBOTLASER1 robot pose fields";
  } else if (mode == "increments") {
    for (size_t i = 1; i < scans.size(); ++i) {
      const Pose2 anchor = *scans[i - 1].reset_after;
      const Pose2 reading = scans[i].odom_before.value_or(anchor);
      scan_odometry[i] = scan_odometry[i - 1] * Between(anchor, reading);
    }
    out.source =
        "wheel odometry increments of the corrected log: each scan's preceding ODOM pose relative "
        "to the previous scan's re-anchoring ODOM line, chained from the origin";
  } else if (mode == "synthetic") {
    Gaussian gauss(o.seed);
    for (size_t i = 1; i < scans.size(); ++i) {
      const Pose2 truth = Between(scans[i - 1].pose, scans[i].pose);
      scan_odometry[i] = scan_odometry[i - 1] * NoisyIncrement(truth, o.noise, gauss);
    }
    out.source =
        "synthetic: true increments of the corrected poses corrupted with seeded noise "
        "(options.odometry_noise, options.seed)";
  } else {
    out.source = "ODOM messages (x y theta)";
  }
  return out;
}

// The range at and beyond which a reading is no return, and why.
struct NoReturn {
  double max_range = 0;
  std::string source;
  int64_t readings = 0;  // readings set to +infinity
};

// Chooses the no-return range and sets those readings of every scan to +infinity.
NoReturn MarkNoReturn(const CarmenOptions& o, const std::string& laser, Parsed* parsed) {
  NoReturn out;
  double& max_range = out.max_range;
  std::string& max_range_source = out.source;
  max_range = parsed->geometry.max_range;
  max_range_source = laser + " maximum_range field";
  if (o.max_range_m > 0) {
    max_range = o.max_range_m;
    max_range_source = "--max-range";
  } else if (laser == "FLASER") {
    // FLASER carries no maximum range: the sensor's no-return value is the largest reading,
    // repeated across the log (81.91 for mit-csail, 81.83 intel, 50 aces).
    double largest = 0;
    int64_t repeats = 0;
    for (const Scan& s : parsed->scans) {
      if (s.largest_reading > largest) {
        largest = s.largest_reading;
        repeats = 0;
      }
      if (s.largest_reading == largest) repeats += s.largest_repeats;
    }
    if (repeats >= 2) {
      max_range = largest;
      max_range_source =
          "largest reading of the log, repeated " + std::to_string(repeats) + " times";
    } else {
      max_range = largest + 1.0;
      max_range_source = "no repeated maximum reading: none is taken as no return";
    }
  }
  const float no_return_from = static_cast<float>(max_range);
  for (Scan& s : parsed->scans) {
    for (float& r : s.ranges) {
      if (r >= no_return_from) {
        r = std::numeric_limits<float>::infinity();
        ++out.readings;
      }
    }
  }
  return out;
}

// The log's description: name, time base, laser calibration (mount from ROBOTLASER1 poses or
// the FLASER offset parameter).
log::LogInfo CarmenLogInfo(const fs::path& file, const CarmenOptions& o, const Parsed& parsed,
                           const std::string& laser, double max_range,
                           const std::string& odometry_source, bool corrected) {
  const std::vector<Scan>& scans = parsed.scans;
  const bool restamp = o.restamp_period_s > 0;
  log::LogInfo info;
  info.name = file.filename().string();
  for (const char* ext : {".gz", ".clf", ".log"}) {
    if (info.name.size() > std::strlen(ext) &&
        info.name.compare(info.name.size() - std::strlen(ext), std::strlen(ext), ext) == 0) {
      info.name.resize(info.name.size() - std::strlen(ext));
    }
  }
  info.source = "carmen";
  char offset_text[64];
  std::snprintf(offset_text, sizeof offset_text, "%.6f", o.time_offset_s);
  info.time_base = restamp ? "synthetic: scan index x restamp period (recorded stamps lost)"
                           : std::string("carmen ipc_timestamp") +
                                 (o.time_offset_s != 0 ? std::string(" + ") + offset_text + " s"
                                                       : std::string());
  info.odometry_source = odometry_source;
  log::LaserCalibration calibration;
  calibration.beam_count = parsed.geometry.beams;
  calibration.angle_min_rad = parsed.geometry.angle_min;
  calibration.angle_increment_rad = parsed.geometry.increment;
  calibration.range_min_m = 0.0;
  calibration.range_max_m = max_range;
  if (laser == "ROBOTLASER1") {
    calibration.base_from_laser = Between(scans.front().pose, scans.front().laser_pose);
  } else if (const auto it = parsed.params.find("robot_frontlaser_offset");
             it != parsed.params.end() && laser == "FLASER") {
    double offset = 0;
    if (text::ParseDouble(it->second, &offset) && std::isfinite(offset)) {
      calibration.base_from_laser.x = offset;
    }
  }
  info.laser = calibration;
  info.has_odometry = true;
  info.has_ground_truth = corrected;
  return info;
}

}  // namespace

void ImportCarmen(const Options& options, const std::string& tool) {
  const CarmenOptions& o = options.carmen;
  CheckCarmenOptions(o);
  const fs::path& file = options.input;

  const std::string content = ReadMaybeGzip(file);
  Parsed parsed = Parse(file, content, o.laser);
  std::vector<Scan>& scans = parsed.scans;
  if (scans.empty()) throw ErrorInFile(file, "no laser scans");
  const std::string laser = PickLaser(o.laser, parsed.counts, file);
  const Correction correction = DetectCorrection(parsed, o.corrected);
  const bool corrected = correction.corrected;

  // Stamps.
  const bool restamp = o.restamp_period_s > 0;
  std::vector<double> stamps(scans.size());
  std::vector<int64_t> lines(scans.size());
  for (size_t i = 0; i < scans.size(); ++i) {
    stamps[i] = restamp ? static_cast<double>(i) * o.restamp_period_s : scans[i].stamp;
    lines[i] = scans[i].line;
  }
  const std::vector<size_t> keep =
      OrderedSubset(stamps, lines, o.unordered_stamps, file, laser.c_str());

  const std::string mode = OdometryMode(o, parsed, correction, laser, file);
  const ScanOdometry scan_odometry = OdometryOfScans(mode, scans, o, laser);
  // ODOM stream for the odom mode: its own stamps, ordered by the same policy.
  std::vector<size_t> odom_keep;
  if (mode == "odom") {
    std::vector<double> odom_stamps;
    std::vector<int64_t> odom_lines;
    for (const Odom& od : parsed.odometry) {
      odom_stamps.push_back(od.stamp);
      odom_lines.push_back(od.line);
    }
    odom_keep = OrderedSubset(odom_stamps, odom_lines, o.unordered_stamps, file, "ODOM");
  }
  const NoReturn no_return = MarkNoReturn(o, laser, &parsed);

  // Everything is checked: write the log.
  log::LogWriter writer(options.out, CarmenLogInfo(file, o, parsed, laser, no_return.max_range,
                                                   scan_odometry.source, corrected));
  for (size_t i : keep) {
    writer.AddScan({stamps[i] + o.time_offset_s, scans[i].ranges});
  }
  if (mode == "odom") {
    for (size_t i : odom_keep) {
      writer.AddOdometry({parsed.odometry[i].stamp + o.time_offset_s, parsed.odometry[i].pose});
    }
  } else {
    for (size_t i : keep) {
      writer.AddOdometry({stamps[i] + o.time_offset_s, scan_odometry.poses[i]});
    }
  }
  if (corrected) {
    trajectory::Trajectory truth;
    for (size_t i : keep) {
      truth.push_back({stamps[i] + o.time_offset_s, Pose3FromPose2(scans[i].pose)});
    }
    writer.SetGroundTruth(truth);
  }
  writer.AddInput(file, "carmen");

  // The options as used: the laser, odometry and maximum range chosen, whether it is corrected.
  CarmenOptions used = o;
  used.laser = laser;
  used.odometry = mode;
  used.max_range_m = no_return.max_range;
  Json effective = {{"source", "carmen"}};
  effective.update(CarmenOptionTable().ToJson(used));
  effective["corrected"] = corrected;
  if (mode == "synthetic") {
    effective["odometry_noise"] = OdometryNoiseTable().ToJson(o.noise);
  } else {
    effective.erase("seed");  // only the synthetic odometry draws from it
  }
  writer.SetProvenance(tool, effective);

  Json dropped = Json::array();
  {
    size_t k = 0;
    for (size_t i = 0; i < scans.size(); ++i) {
      if (k < keep.size() && keep[k] == i) {
        ++k;
      } else {
        dropped.push_back(scans[i].line);
      }
    }
  }
  Json messages = Json::object();
  for (const auto& [name, count] : parsed.counts) messages[name] = count;
  writer.SetReport({{"messages", messages},
                    {"scans", keep.size()},
                    {"dropped_scan_lines", dropped},
                    {"no_return_readings", no_return.readings},
                    {"max_range_source", no_return.source},
                    {"odometry_samples", mode == "odom" ? odom_keep.size() : keep.size()},
                    {"corrected_detected", correction.looks_corrected},
                    {"reanchoring_odom_lines", correction.resets}});
  writer.Finish();
}

}  // namespace strata::import
