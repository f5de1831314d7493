#pragma once
// A trajectory against its ground truth: stamps associated, then the absolute trajectory error
// (after an SE(3) or Sim(3) Umeyama alignment) and the relative pose error, as TUM's benchmark
// tools define them. strata-eval prints them; the bundle puts them in its manifest's metrics.
#include <cstddef>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "formats/trajectory/tum.h"

namespace strata::truth {

// Pairs (estimate index, reference index) whose stamps differ by at most `max_dt`, one-to-one,
// chosen greedily by smallest difference (as TUM's associate.py), sorted by estimate index.
std::vector<std::pair<size_t, size_t>> Associate(const trajectory::Trajectory& estimate,
                                                 const trajectory::Trajectory& reference,
                                                 double max_dt);

struct ErrorStats {
  size_t count = 0;
  double rmse = 0, mean = 0, median = 0, std = 0, min = 0, max = 0;  // std: sample (n − 1)
};
ErrorStats Stats(std::vector<double> values);

struct AteOptions {
  bool sim3 = false;     // align with a similarity (scale too), else SE(3)
  double max_dt = 0.02;  // association tolerance, seconds
};
struct AteResult {
  size_t estimate_poses = 0, reference_poses = 0;
  ErrorStats translation_m;  // ‖aligned estimate position − reference position‖ per matched pose
  double scale = 1.0;        // the Sim(3) scale (1 for SE(3))
  Eigen::Isometry3d reference_from_estimate = Eigen::Isometry3d::Identity();  // rigid part
};
// Umeyama alignment of the estimate's positions onto the reference's, then the residuals.
// Throws Error if fewer than 3 poses match.
AteResult ComputeAte(const trajectory::Trajectory& estimate,
                     const trajectory::Trajectory& reference, const AteOptions& options);

struct RpeOptions {
  double delta_s = 1.0;  // pose pairs about this far apart in time
  double max_dt = 0.02;  // association tolerance, seconds
};
struct RpeResult {
  ErrorStats translation_m;
  ErrorStats rotation_deg;
};
// E = (Q_i⁻¹ Q_j)⁻¹ (P_i⁻¹ P_j) over matched pairs i < j with stamp_j − stamp_i ≥ delta (the
// first such j); translation ‖t(E)‖, rotation angle(E).
RpeResult ComputeRpe(const trajectory::Trajectory& estimate,
                     const trajectory::Trajectory& reference, const RpeOptions& options);

// The angle of a rotation, degrees (stable near 0).
double RotationAngleDeg(const Eigen::Matrix3d& r);

}  // namespace strata::truth
