#include "core/visual/plane.h"

#include <cmath>

#include <Eigen/Eigenvalues>

#include "core/visual/rigid.h"

namespace strata::visual {

Plane FitPlaneRansac(const std::vector<Eigen::Vector3f>& points, const PlaneOptions& options,
                     const std::vector<uint8_t>& used) {
  Plane best;
  std::vector<int> free;
  for (size_t i = 0; i < points.size(); ++i) {
    if (used.empty() || !used[i]) free.push_back(static_cast<int>(i));
  }
  if (free.size() < 3) return best;
  const Eigen::Vector3d axis = options.axis.normalized();
  const double cos_limit = std::cos(options.max_angle_rad);
  SplitMix64 rng(options.seed);
  size_t best_count = 0;
  Eigen::Vector3d best_n = axis;
  double best_d = 0;
  for (int it = 0; it < options.iterations; ++it) {
    const Eigen::Vector3d a = points[free[rng.Below(free.size())]].cast<double>();
    const Eigen::Vector3d b = points[free[rng.Below(free.size())]].cast<double>();
    const Eigen::Vector3d c = points[free[rng.Below(free.size())]].cast<double>();
    Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.norm() < 1e-9) continue;
    n.normalize();
    if (n.dot(axis) < 0) n = -n;
    if (n.dot(axis) < cos_limit) continue;
    const double d = -n.dot(a);
    size_t count = 0;
    for (int i : free) {
      if (std::abs(n.dot(points[i].cast<double>()) + d) <= options.inlier_threshold_m) ++count;
    }
    if (count > best_count) {
      best_count = count;
      best_n = n;
      best_d = d;
    }
  }
  if (best_count < 3) return best;
  // Least-squares refinement on the inliers (twice: the inlier set follows the refined plane).
  for (int round = 0; round < 2; ++round) {
    std::vector<int> inliers;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (int i : free) {
      if (std::abs(best_n.dot(points[i].cast<double>()) + best_d) <= options.inlier_threshold_m) {
        inliers.push_back(i);
        mean += points[i].cast<double>();
      }
    }
    if (inliers.size() < 3) return best;
    mean /= static_cast<double>(inliers.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (int i : inliers) {
      const Eigen::Vector3d q = points[i].cast<double>() - mean;
      cov += q * q.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
    Eigen::Vector3d n = eig.eigenvectors().col(0).normalized();
    if (n.dot(axis) < 0) n = -n;
    best_n = n;
    best_d = -n.dot(mean);
    best.inliers = std::move(inliers);
  }
  best.found = best_n.dot(axis) >= cos_limit;
  best.normal = best_n;
  best.offset = best_d;
  return best;
}

}  // namespace strata::visual
