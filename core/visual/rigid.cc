#include "core/visual/rigid.h"

#include "types/skew.h"

#include <algorithm>
#include <cmath>

#include <Eigen/SVD>

namespace strata::visual {

std::optional<Eigen::Isometry3d> FitRigid(const std::vector<Eigen::Vector3d>& b_points,
                                          const std::vector<Eigen::Vector3d>& a_points) {
  const size_t n = std::min(b_points.size(), a_points.size());
  if (n < 3) return std::nullopt;
  Eigen::Vector3d mean_b = Eigen::Vector3d::Zero(), mean_a = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    mean_b += b_points[i];
    mean_a += a_points[i];
  }
  mean_b /= static_cast<double>(n);
  mean_a /= static_cast<double>(n);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < n; ++i) cov += (a_points[i] - mean_a) * (b_points[i] - mean_b).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d s = svd.singularValues();
  if (!(s(0) > 0.0) || s(1) < 1e-9 * s(0)) return std::nullopt;
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0) d(2, 2) = -1.0;
  Eigen::Isometry3d a_from_b = Eigen::Isometry3d::Identity();
  a_from_b.linear() = svd.matrixU() * d * svd.matrixV().transpose();
  a_from_b.translation() = mean_a - a_from_b.linear() * mean_b;
  return a_from_b;
}

namespace {

std::vector<int> Inliers(const std::vector<Eigen::Vector3d>& b,
                         const std::vector<Eigen::Vector3d>& a, const Eigen::Isometry3d& a_from_b,
                         double threshold_sq) {
  std::vector<int> inliers;
  for (size_t i = 0; i < b.size(); ++i) {
    if ((a[i] - a_from_b * b[i]).squaredNorm() < threshold_sq)
      inliers.push_back(static_cast<int>(i));
  }
  return inliers;
}

}  // namespace

RansacResult RansacRigid(const std::vector<Eigen::Vector3d>& b_points,
                         const std::vector<Eigen::Vector3d>& a_points,
                         const RansacOptions& options) {
  RansacResult result;
  const size_t n = std::min(b_points.size(), a_points.size());
  if (n < 3 || static_cast<int>(n) < options.min_inliers) return result;
  const double threshold_sq = options.inlier_threshold_m * options.inlier_threshold_m;
  SplitMix64 rng(options.seed);
  std::vector<int> best;
  int max_iterations = options.max_iterations;
  std::vector<Eigen::Vector3d> sb(3), sa(3);
  int it = 0;
  for (; it < max_iterations; ++it) {
    size_t idx[3];
    idx[0] = rng.Below(n);
    do idx[1] = rng.Below(n);
    while (idx[1] == idx[0]);
    do idx[2] = rng.Below(n);
    while (idx[2] == idx[0] || idx[2] == idx[1]);
    for (int k = 0; k < 3; ++k) {
      sb[k] = b_points[idx[k]];
      sa[k] = a_points[idx[k]];
    }
    // Rigid motion preserves distances: reject samples whose triangle sides disagree.
    bool consistent = true;
    for (int k = 0; k < 3 && consistent; ++k) {
      const double db = (sb[k] - sb[(k + 1) % 3]).norm();
      const double da = (sa[k] - sa[(k + 1) % 3]).norm();
      if (std::abs(db - da) > 2.0 * options.inlier_threshold_m) consistent = false;
    }
    if (!consistent) continue;
    const auto model = FitRigid(sb, sa);
    if (!model) continue;
    std::vector<int> inliers = Inliers(b_points, a_points, *model, threshold_sq);
    if (inliers.size() > best.size()) {
      best = std::move(inliers);
      const double ratio = static_cast<double>(best.size()) / static_cast<double>(n);
      const double p_fail = 1.0 - ratio * ratio * ratio;
      if (p_fail <= 1e-12) {
        max_iterations = std::min(max_iterations, it + 1);
      } else {
        const double needed = std::log(1.0 - options.confidence) / std::log(p_fail);
        if (needed < max_iterations)
          max_iterations = std::max(it + 1, static_cast<int>(std::ceil(needed)));
      }
    }
  }
  result.iterations = it;
  if (static_cast<int>(best.size()) < std::max(3, options.min_inliers)) {
    result.inliers = std::move(best);
    return result;
  }
  Eigen::Isometry3d model = Eigen::Isometry3d::Identity();
  for (int round = 0; round < 3; ++round) {
    std::vector<Eigen::Vector3d> ib, ia;
    for (int i : best) {
      ib.push_back(b_points[i]);
      ia.push_back(a_points[i]);
    }
    const auto refit = FitRigid(ib, ia);
    if (!refit) return result;
    model = *refit;
    std::vector<int> grown = Inliers(b_points, a_points, model, threshold_sq);
    const bool grew = grown.size() > best.size();
    best = std::move(grown);
    if (!grew) break;
  }
  if (static_cast<int>(best.size()) < options.min_inliers) return result;
  double sum_sq = 0.0;
  for (int i : best) sum_sq += (a_points[i] - model * b_points[i]).squaredNorm();
  result.success = true;
  result.a_from_b = model;
  result.rmse_m = std::sqrt(sum_sq / static_cast<double>(best.size()));
  result.inliers = std::move(best);
  return result;
}

Eigen::Matrix<double, 6, 6> InformationToBase(const Eigen::Matrix<double, 6, 6>& camera_information,
                                              const Eigen::Isometry3d& base_from_camera) {
  const Eigen::Matrix3d rt = base_from_camera.rotation().transpose();
  const Eigen::Vector3d t = base_from_camera.translation();
  const Eigen::Matrix3d skew = Skew(t);
  Eigen::Matrix<double, 6, 6> a = Eigen::Matrix<double, 6, 6>::Zero();
  a.topLeftCorner<3, 3>() = rt;
  a.topRightCorner<3, 3>() = -2.0 * rt * skew;
  a.bottomRightCorner<3, 3>() = rt;
  const Eigen::Matrix<double, 6, 6> base = a.transpose() * camera_information * a;
  return 0.5 * (base + base.transpose());
}

}  // namespace strata::visual
