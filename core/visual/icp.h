#pragma once
// Refinement of a rigid transform between two point clouds by ICP (PCL's Generalized-ICP,
// Segal et al. 2009), and the information of the result from its point-to-plane residuals.
// PCL stays inside icp.cc (one translation unit).
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace strata::visual {

struct IcpOptions {
  double voxel_m = 0.04;               // both clouds are voxel-subsampled to this first
  double max_correspondence_m = 0.05;  // pairs farther apart are not used
  int max_iterations = 30;             // GICP iterations at most
  double sigma_floor_m = 0.005;        // information: residual sigma never below this
  double min_overlap = 0.3;            // share of source points with a correspondence
};

using Matrix6d = Eigen::Matrix<double, 6, 6>;

struct IcpResult {
  bool success = false;  // converged with enough overlap
  Eigen::Isometry3d a_from_b = Eigen::Isometry3d::Identity();
  double rmse_m = 0.0;   // RMS point-to-plane residual of the correspondences
  double overlap = 0.0;  // share of (subsampled) source points with a correspondence
  int correspondences = 0;
  // Σ Jᵀ J / σ² over the point-to-plane residuals, in the g2o SE(3) error order (translation,
  // quaternion vector part) for a right perturbation of a_from_b; not scaled for correlation.
  Matrix6d information = Matrix6d::Zero();
};

// Aligns `b` (source) onto `a` (target) starting from `a_from_b_guess`.
IcpResult RefineIcp(const std::vector<Eigen::Vector3f>& a, const std::vector<Eigen::Vector3f>& b,
                    const Eigen::Isometry3d& a_from_b_guess, const IcpOptions& options);

}  // namespace strata::visual
