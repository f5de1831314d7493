#pragma once
// Refinement of a rigid transform between two point clouds by ICP (PCL's Generalized-ICP, Segal
// et al. 2009), and the information of the result from its point-to-plane residuals. PCL stays
// inside icp.cc (one translation unit).
//
// A cloud is prepared once (IcpCloud: voxel-subsampled, its k-d tree, normals and GICP
// covariances) and then aligned against many others: in visual match each keyframe takes part in
// up to 2 x icp_max_gap pairs, and building the tree and the per-point neighbourhoods was 40 % of
// the cost of a pair (cabinet: 15.8 -> 9.4 CPU s, the same bytes).
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace strata::visual {

struct IcpOptions {
  double voxel_m = 0.04;               // both clouds are voxel-subsampled to this first
  double max_correspondence_m = 0.05;  // pairs farther apart are not used
  int max_iterations = 30;             // ICP iterations at most
  // Converged when an iteration moves the translation less than this and changes no element of
  // the rotation matrix by more than epsilon_rotation (PCL's default). 0.1 mm is far below the
  // Kinect's depth noise; the 1e-8 m used before ran every pair to max_iterations (cabinet: the
  // same ATE within 3 mm at a third of the CPU).
  double epsilon_translation_m = 1e-4;
  double epsilon_rotation = 2e-3;
  double sigma_floor_m = 0.005;  // information: residual sigma never below this
  double min_overlap = 0.3;      // share of source points with a correspondence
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

// A cloud ready to be either side of RefineIcp (immutable once built; safe to share between
// threads). Built with the options RefineIcp is then called with.
class IcpCloud {
 public:
  IcpCloud(const std::vector<Eigen::Vector3f>& points, const IcpOptions& options);
  ~IcpCloud();
  IcpCloud(IcpCloud&&) noexcept;
  IcpCloud& operator=(IcpCloud&&) noexcept;
  size_t size() const;  // points after subsampling

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
  friend IcpResult RefineIcp(const IcpCloud&, const IcpCloud&, const Eigen::Isometry3d&,
                             const IcpOptions&);
};

// Aligns `b` (source) onto `a` (target) starting from `a_from_b_guess`.
IcpResult RefineIcp(const IcpCloud& a, const IcpCloud& b, const Eigen::Isometry3d& a_from_b_guess,
                    const IcpOptions& options);
IcpResult RefineIcp(const std::vector<Eigen::Vector3f>& a, const std::vector<Eigen::Vector3f>& b,
                    const Eigen::Isometry3d& a_from_b_guess, const IcpOptions& options);

}  // namespace strata::visual
