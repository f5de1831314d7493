#pragma once
// Refinement of a rigid transform between two point clouds by Generalized-ICP (Segal et al.
// 2009: plane-to-plane cost with per-point covariances), and the information of the result from
// its point-to-plane residuals.
//
// Correspondences are found by projective association (KinectFusion / DVO style): a cloud is in
// its camera's frame (z forward), so the target is indexed once by image position and a source
// point, moved into the target camera's frame, is matched to the nearest target point in the
// cells around its projection (icp.cc: ProjectiveIndex) -- no k-d tree. The cost is minimised by
// Gauss-Newton on the 6x6 normal equations, correspondences re-found every iteration; the
// information pass uses the same association. PCL (its VoxelGrid) stays inside icp.cc.
//
// A cloud is prepared once (IcpCloud: voxel-subsampled, its projective index, covariances and
// normals from its index neighbourhoods) and then aligned against many others: in visual match
// each keyframe takes part in up to 2 x icp_max_gap pairs.
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace strata::visual {

struct IcpOptions {
  double voxel_m = 0.04;  // both clouds are voxel-subsampled to this first (> 0); it also sets the
                          // projective index's cell: one voxel at the point's depth
  double max_correspondence_m = 0.05;  // pairs farther apart are not used
  int max_iterations = 30;             // Gauss-Newton steps at most
  // Converged when a step moves no translation element more than this and no element of the
  // rotation matrix more than epsilon_rotation (PCL's GICP test and default) ...
  double epsilon_translation_m = 1e-4;
  double epsilon_rotation = 2e-3;
  // ... or lowers the mean GICP cost by less than this share; the transform of the lowest cost is
  // kept. Past that point re-association only slides the clouds along their weakly constrained
  // directions at a constant cost (on the cabinet, along the floor and the cabinet's face; the
  // ATE for this value and its neighbours: bench/results.rgbd.txt).
  double min_cost_decrease = 0.01;
  double sigma_floor_m = 0.005;  // information: residual sigma never below this
  double min_overlap = 0.3;      // share of source points with a correspondence
  // Every n-th point of the subsampled source (in the voxel grid's order, so spread over the
  // cloud) takes part in the cost and the information; the target keeps every point (its
  // correspondences, covariances and normals). Each GICP evaluation costs one lookup per source
  // point; fewer residuals also mean less information (stages/merge/README.md: why merge keeps 1).
  int source_stride = 1;
};

using Matrix6d = Eigen::Matrix<double, 6, 6>;

struct IcpResult {
  bool success = false;  // enough correspondences and overlap
  Eigen::Isometry3d a_from_b = Eigen::Isometry3d::Identity();
  double rmse_m = 0.0;   // RMS point-to-plane residual of the correspondences
  double overlap = 0.0;  // share of (subsampled) source points with a correspondence
  int correspondences = 0;
  int iterations = 0;  // Gauss-Newton iterations run
  // Σ Jᵀ J / σ² over the point-to-plane residuals, in the g2o SE(3) error order (translation,
  // quaternion vector part) for a right perturbation of a_from_b; not scaled for correlation.
  Matrix6d information = Matrix6d::Zero();
};

// A cloud ready to be either side of RefineIcp (immutable once built; safe to share between
// threads). Built with the options RefineIcp is then called with.
class IcpCloud {
 public:
  // Error when options.voxel_m is not positive.
  IcpCloud(const std::vector<Eigen::Vector3f>& points, const IcpOptions& options);
  ~IcpCloud();
  IcpCloud(IcpCloud&&) noexcept;
  IcpCloud& operator=(IcpCloud&&) noexcept;
  size_t size() const;         // points after subsampling
  size_t planar_size() const;  // of those, the points with a normal (enough neighbours)

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
  friend IcpResult RefineIcp(const IcpCloud&, const IcpCloud&, const Eigen::Isometry3d&,
                             const IcpOptions&);
};

// Aligns `b` (source) onto `a` (target) starting from `a_from_b_guess`. Both clouds are in their
// own camera frames (a source point is projected into a's camera).
IcpResult RefineIcp(const IcpCloud& a, const IcpCloud& b, const Eigen::Isometry3d& a_from_b_guess,
                    const IcpOptions& options);
IcpResult RefineIcp(const std::vector<Eigen::Vector3f>& a, const std::vector<Eigen::Vector3f>& b,
                    const Eigen::Isometry3d& a_from_b_guess, const IcpOptions& options);

}  // namespace strata::visual
