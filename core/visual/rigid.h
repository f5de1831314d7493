#pragma once
// Rigid transforms between 3D point sets: the closed-form least-squares fit (Umeyama 1991 without
// scale, equivalent to Kabsch) and RANSAC over 3-point samples for 3D-3D correspondences.
//
// Given pairs (p_i in frame b, q_i in frame a), Fit returns a_from_b minimising
//   sum_i || q_i - (R p_i + t) ||^2
// with R = U diag(1, 1, det(U V^T)) V^T from the SVD of the cross-covariance
// sum_i (q_i - q̄)(p_i - p̄)^T = U S V^T, and t = q̄ - R p̄.
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Geometry>

namespace strata::visual {

// Least-squares a_from_b from paired points; nullopt when fewer than 3 pairs or degenerate
// (points collinear: the second singular value below 1e-9 of the first).
std::optional<Eigen::Isometry3d> FitRigid(const std::vector<Eigen::Vector3d>& b_points,
                                          const std::vector<Eigen::Vector3d>& a_points);

struct RansacOptions {
  double inlier_threshold_m = 0.03;  // a pair is an inlier when |q - T p| is below this
  int max_iterations = 500;          // 3-point samples drawn at most
  int min_inliers = 12;              // fewer inliers than this is a failure
  double confidence = 0.999;         // stops early when this probability of success is reached
  uint64_t seed = 1;                 // random samples are a pure function of this seed
};

struct RansacResult {
  bool success = false;
  Eigen::Isometry3d a_from_b = Eigen::Isometry3d::Identity();
  std::vector<int> inliers;  // indices of inlier pairs, increasing
  double rmse_m = 0.0;       // RMS residual of the inliers after the final fit
  int iterations = 0;
};

// RANSAC of FitRigid on 3-point samples, then a refit on all inliers (repeated until the inlier
// set stops growing, at most 3 times). Deterministic for a given seed.
RansacResult RansacRigid(const std::vector<Eigen::Vector3d>& b_points,
                         const std::vector<Eigen::Vector3d>& a_points,
                         const RansacOptions& options);

// The information of a relative-pose constraint measured between camera frames, expressed for
// the same constraint between the base frames (measurement base_from_camera · Z ·
// camera_from_base), both in the g2o SE(3) error order (translation, quaternion vector part). The
// error of the base edge is the camera edge's conjugated by base_from_camera = (R, t): e_cam = A
// e_base with A = [[Rᵀ, −2 Rᵀ[t]×], [0, Rᵀ]] (the adjoint of camera_from_base in these coordinates;
// the 2 because the error's rotation part is half the angle), so Ω_base = Aᵀ Ω_cam A and χ² is the
// same in both frames (exactly for a translation error, to first order otherwise).
Eigen::Matrix<double, 6, 6> InformationToBase(const Eigen::Matrix<double, 6, 6>& camera_information,
                                              const Eigen::Isometry3d& base_from_camera);

// A small deterministic generator (SplitMix64): the same sequence on every platform, unlike
// the standard distributions.
class SplitMix64 {
 public:
  explicit SplitMix64(uint64_t seed) : state_(seed) {}
  uint64_t Next() {
    uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  // Uniform in [0, n) (n > 0), by rejection so there is no modulo bias.
  uint64_t Below(uint64_t n) {
    const uint64_t limit = UINT64_MAX - UINT64_MAX % n;
    uint64_t v;
    do v = Next();
    while (v >= limit);
    return v % n;
  }

 private:
  uint64_t state_;
};

}  // namespace strata::visual
