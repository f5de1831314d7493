#pragma once
// One RGB-D keyframe pair: ORB descriptors by Hamming distance (ratio test and cross check), then
// RANSAC of a rigid transform on the 3D-3D correspondences (3-point samples, Umeyama fit) with a
// minimum inlier count, optionally refined by ICP on the two node clouds. The visual front end
// (stages/match/visual) and the visual-to-laser merge (stages/merge) match their pairs with it.
//
// Information of an accepted pair: H = s · Σ_inliers Jᵢᵀ Jᵢ / σ², Jᵢ = ∂(q − (R p + t))/∂(t, θ)
// = [I, −[p]×] (p in the newer frame, right perturbation of the fit), σ = max(inlier RMSE,
// sigma_floor_m), mapped to the g2o error (translation, quaternion vector part ≈ θ/2, so the
// rotation block is ×4, cross terms ×2); s < 1 accounts for the correlation of neighbouring
// features.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/visual/icp.h"
#include "core/visual/matching.h"
#include "formats/features/features.h"

namespace strata::visual {

struct PairOptions {
  int window = 3;                       // each keyframe is matched against this many predecessors
  MatchOptions descriptor;              // Hamming matching (ratio, cross check)
  double inlier_threshold_m = 0.03;     // RANSAC inlier distance, metres
  int ransac_iterations = 1000;         // RANSAC samples at most
  int min_inliers = 10;                 // fewer inliers: the pair is refused
  double min_inlier_ratio = 0.0;        // inliers / correspondences below: refused
  double max_translation_m = 1.0;       // implausible jumps between keyframes are refused
  double max_rotation_rad = 0.8;        // implausible turns between keyframes are refused
  double sigma_floor_m = 0.01;          // information: residual sigma never below this
  double information_scale = 0.1;       // information: feature correlation factor
  bool icp = true;                      // refine accepted pairs by ICP on the node clouds
  IcpOptions icp_options = {0.02};      // ICP subsampling, distances, overlap
  int icp_max_gap = 3;                  // ICP only for pairs at most this many keyframes apart
  double icp_information_scale = 0.05;  // ICP information: point correlation factor
  double icp_max_change_m = 0.10;       // ICP moving RANSAC's answer farther: ICP refused
  double icp_max_change_rad = 0.10;     // ... or turning it more than this
  uint64_t seed = 1;                    // RANSAC seed (outputs are a function of it)
};

struct PairResult {
  int64_t from = 0;  // older keyframe
  int64_t to = 0;    // newer keyframe
  bool accepted = false;
  std::string reason;   // why it was accepted or refused
  int matches = 0;      // descriptor matches with 3D points on both sides
  int inliers = 0;      // RANSAC inliers
  double rmse_m = 0.0;  // inlier RMS residual
  Eigen::Isometry3d from_from_to = Eigen::Isometry3d::Identity();                 // camera frames
  Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Zero();  // g2o order
  bool icp_refined = false;  // the transform and information come from ICP
  double icp_rmse_m = 0.0;
  double icp_overlap = 0.0;
};

// Matches keyframe `to` against keyframe `from` (both with 3D points in their camera frames).
PairResult MatchPair(const features::Keyframe& from, const features::Keyframe& to,
                     const PairOptions& options);

// The information matrix (g2o SE(3) error order) of a fit a_from_b from its inlier pairs.
Eigen::Matrix<double, 6, 6> FitInformation(const std::vector<Eigen::Vector3d>& b_points,
                                           const Eigen::Isometry3d& a_from_b, double rmse_m,
                                           const PairOptions& options);

// Refines an accepted pair by ICP of `to`'s cloud onto `from`'s (camera frames), each prepared
// once with options.icp_options.
void RefinePair(const IcpCloud& from, const IcpCloud& to, const PairOptions& options,
                PairResult* pair);

}  // namespace strata::visual
