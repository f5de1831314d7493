#include "formats/trajectory/tum.h"

#include <cmath>
#include <cstdio>
#include <string>

#include "common/error.h"
#include "common/file_io.h"
#include "common/text.h"

namespace strata::trajectory {
namespace fs = std::filesystem;

namespace {

constexpr const char* kFormatLine = "# strata.trajectory";
constexpr double kMaxQuaternionNormError = 0.1;
constexpr uint64_t kMaxFileBytes = uint64_t{2} << 30;

std::string Fixed9(double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.9f", v);
  return buffer;
}

// A "# strata.trajectory N ..." comment: N must be a version we read.
void CheckFormatLine(std::string_view line, const fs::path& name, int64_t number) {
  const std::string_view head(kFormatLine);
  if (line.substr(0, head.size()) != head) return;
  const auto fields = text::Fields(line.substr(head.size()));
  int64_t version = 0;
  if (fields.empty() || !text::ParseInt64(fields[0], &version)) {
    throw ErrorAtLine(name, number, "expected an integer version after '# strata.trajectory'");
  }
  if (version != kVersion) {
    throw ErrorAtLine(name, number,
                      "strata.trajectory version " + std::to_string(version) +
                          " is not supported (this build reads version " +
                          std::to_string(kVersion) + ")");
  }
}

}  // namespace

Trajectory ParseTum(std::string_view content, const fs::path& name) {
  static const char* kColumns[8] = {"timestamp", "tx", "ty", "tz", "qx", "qy", "qz", "qw"};
  Trajectory trajectory;
  text::Lines lines(content);
  std::string_view line;
  while (lines.Next(&line)) {
    const int64_t n = lines.number();
    const auto fields = text::Fields(line);
    if (fields.empty()) continue;
    if (fields[0].front() == '#') {
      CheckFormatLine(line.substr(line.find('#')), name, n);
      continue;
    }
    if (fields.size() != 8) {
      throw ErrorAtLine(name, n,
                        "expected 8 columns 'timestamp tx ty tz qx qy qz qw', found " +
                            std::to_string(fields.size()));
    }
    double v[8];
    for (int i = 0; i < 8; ++i) v[i] = text::FiniteNumber(name, n, fields[i], kColumns[i]);
    Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    const double norm = q.norm();
    if (std::abs(norm - 1.0) > kMaxQuaternionNormError) {
      char what[160];
      std::snprintf(what, sizeof what,
                    "quaternion (qx qy qz qw) has norm %.6g: not a rotation (expected a unit "
                    "quaternion, within %.1f)",
                    norm, kMaxQuaternionNormError);
      throw ErrorAtLine(name, n, what);
    }
    q.normalize();
    if (!trajectory.empty() && v[0] < trajectory.back().stamp) {
      throw ErrorAtLine(name, n,
                        "timestamp " + std::string(fields[0]) + " is before the previous " +
                            Fixed9(trajectory.back().stamp) + " (stamps must not go backwards)");
    }
    StampedPose pose{v[0], Eigen::Isometry3d::Identity()};
    pose.pose.linear() = q.toRotationMatrix();
    pose.pose.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    trajectory.push_back(pose);
  }
  return trajectory;
}

Trajectory ReadTum(const fs::path& path) {
  return ParseTum(ReadFileText(path, kMaxFileBytes), path);
}

std::string FormatTum(const Trajectory& trajectory) {
  std::string out = std::string(kFormatLine) + " " + std::to_string(kVersion) +
                    " (TUM: timestamp tx ty tz qx qy qz qw)\n";
  char line[320];
  for (size_t i = 0; i < trajectory.size(); ++i) {
    const StampedPose& p = trajectory[i];
    const Eigen::Vector3d t = p.pose.translation();
    Eigen::Quaterniond q(p.pose.rotation());
    q.normalize();
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    if (!std::isfinite(p.stamp) || !t.allFinite() || !q.coeffs().allFinite()) {
      throw Error("trajectory pose " + std::to_string(i) + " is not finite");
    }
    if (i > 0 && p.stamp < trajectory[i - 1].stamp) {
      throw Error("trajectory pose " + std::to_string(i) + " stamp " + Fixed9(p.stamp) +
                  " is before the previous " + Fixed9(trajectory[i - 1].stamp));
    }
    // Avoid "-0.000000000": the same pose always prints the same bytes.
    auto z = [](double x) { return std::abs(x) < 5e-10 ? 0.0 : x; };
    std::snprintf(line, sizeof line, " %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", z(t.x()), z(t.y()),
                  z(t.z()), z(q.x()), z(q.y()), z(q.z()), z(q.w()));
    out += text::FormatStamp(p.stamp);
    out += line;
  }
  return out;
}

void WriteTum(const fs::path& path, const Trajectory& trajectory) {
  WriteFileAtomic(path, FormatTum(trajectory));
}

}  // namespace strata::trajectory
