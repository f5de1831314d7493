#pragma once
// Trajectories in the TUM RGB-D text format (spec: formats/trajectory/README.md):
//
//   # strata.trajectory 1 (TUM: timestamp tx ty tz qx qy qz qw)
//   1305031449.799600 1.233400000 -0.011300000 1.694100000 0.790700000 0.439300000 ...
//
// one pose per line, `target_from_source` (e.g. map_from_base), metres, Hamilton unit quaternion
// with w last. Readable by TUM's evaluate_ate.py / evaluate_rpe.py and by evo (`evo_ape tum`).
#include <filesystem>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

namespace strata::trajectory {

inline constexpr const char* kFormat = "strata.trajectory";
inline constexpr int kVersion = 1;

struct StampedPose {
  double stamp;
  Eigen::Isometry3d pose;
};
using Trajectory = std::vector<StampedPose>;

// Reads a TUM file: '#' comment lines and blank lines are skipped, every other line has 8
// whitespace-separated finite numbers. Refuses NaN/inf, a quaternion that is not a rotation
// (norm outside 1 ± 0.1, e.g. zero), stamps that go backwards (equal stamps are accepted: TUM's
// own ground truth repeats a few), and a "# strata.trajectory N" line of an unknown version.
// Quaternions are normalised. Errors name the file and line.
Trajectory ReadTum(const std::filesystem::path& path);
// The same on text in memory; `name` is used in error messages.
Trajectory ParseTum(std::string_view text, const std::filesystem::path& name);

// Writes atomically: the format line, then per pose the stamp as the shortest fixed-point text
// that reads back exactly (at least 6 decimals), and "%.9f" for the pose (translations to the
// nanometre, quaternion components to 1e-9), single spaces, quaternion with w >= 0. Refuses
// non-finite poses and stamps that go backwards.
void WriteTum(const std::filesystem::path& path, const Trajectory& trajectory);
// The text WriteTum writes.
std::string FormatTum(const Trajectory& trajectory);

}  // namespace strata::trajectory
