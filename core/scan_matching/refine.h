#pragma once
// The Ceres refinement on the bicubic-interpolated field, whose curvature gives the information
// matrix of the match and, through its eigenvalues, detects degenerate scans (corridors) where the
// fit constrains one translation direction poorly.
#include <Eigen/Core>

#include "common/parallel.h"
#include "core/scan_matching/likelihood_field.h"
#include "core/scan_matching/points.h"
#include "types/pose2.h"

namespace strata::scan_matching {

struct RefineOptions {
  double translation_weight = 0.0;  // pull towards `prior`, per metre (Cartographer's)
  double rotation_weight = 0.0;     // pull towards `prior`, per radian
  int max_iterations = 20;
};

struct RefineResult {
  Pose2 pose;  // map_from_base
  // Curvature of the fit at the solution over (x, y, yaw), map frame: -d2S/dpose2 of the summed
  // bicubic field value S. Each point on a surface contributes about n n^T / sigma^2 (n its
  // surface normal), the information of a point-to-line fit with noise sigma; points off any
  // surface contribute nothing. (J^T J of the residuals 1 - F is useless here: at the optimum
  // every point sits on a peak of F, where its gradient vanishes.)
  Eigen::Matrix3d hessian = Eigen::Matrix3d::Zero();
  double score = 0.0;  // mean bicubic field value at the solution
  int point_count = 0;
};

// Minimises sum_i (1 - F(map_from_base * p_i)) (F bicubic; residual sqrt(1 - F), which is
// proportional to the distance to the nearest surface near one and saturates far from it) plus
// the optional prior terms.
RefineResult Refine(const LikelihoodField& field, const Points& points_base, const Pose2& initial,
                    const Pose2& prior, const RefineOptions& options);
// The same with the curvature's score evaluations shared among the pool's threads (same result;
// the Ceres solve itself stays on one thread).
RefineResult Refine(const LikelihoodField& field, const Points& points_base, const Pose2& initial,
                    const Pose2& prior, const RefineOptions& options, WorkerPool* pool);

// Curvature of the fit (see RefineResult::hessian) by central differences of the bicubic score.
Eigen::Matrix3d ScoreHessian(const LikelihoodField& field, const Points& points_base,
                             const Pose2& map_from_base);
// The information of a match in the map frame (x, y, yaw): the fit's curvature times `scale`
// (scale < 1 accounts for the correlation between neighbouring beams), made positive definite.
Eigen::Matrix3d MatchInformation(const RefineResult& result, double scale);

struct Degeneracy {
  bool degenerate = false;
  double ratio = 1.0;                                    // smallest / largest eigenvalue (x, y)
  Eigen::Vector2d weak_axis = Eigen::Vector2d::UnitX();  // unit, map frame
};
// Degenerate when the translational block of the Hessian has eigenvalue ratio < min_ratio.
Degeneracy DetectDegeneracy(const Eigen::Matrix3d& hessian, double min_ratio);

// The information with nothing left along the weak translation axis `weak` (unit, same frame):
// used for degenerate fits, whose pose along that axis comes from elsewhere (odometry).
Eigen::Matrix3d WithoutWeakAxis(const Eigen::Matrix3d& information, const Eigen::Vector2d& weak);

// Rotates a map-frame information (x, y, yaw) into the frame of a pose with yaw `yaw_rad`.
Eigen::Matrix3d InformationInFrame(const Eigen::Matrix3d& map_information, double yaw_rad);

}  // namespace strata::scan_matching
