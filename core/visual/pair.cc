#include "core/visual/pair.h"

#include <cmath>
#include <cstdio>

#include "core/visual/rigid.h"
#include "types/skew.h"

namespace strata::visual {
namespace {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

double RotationAngle(const Eigen::Isometry3d& t) { return Eigen::AngleAxisd(t.rotation()).angle(); }

std::string Format(const char* fmt, double a, double b = 0) {
  char buffer[160];
  std::snprintf(buffer, sizeof buffer, fmt, a, b);
  return buffer;
}

}  // namespace

Matrix6d FitInformation(const std::vector<Eigen::Vector3d>& b_points,
                        const Eigen::Isometry3d& /*a_from_b*/, double rmse_m,
                        const PairOptions& options) {
  Matrix6d h = Matrix6d::Zero();
  Eigen::Matrix<double, 3, 6> j;
  for (const Eigen::Vector3d& p : b_points) {
    j.leftCols<3>().setIdentity();
    j.rightCols<3>() = -Skew(p);
    h += j.transpose() * j;
  }
  const double sigma = std::max(rmse_m, options.sigma_floor_m);
  h *= options.information_scale / (sigma * sigma);
  // θ = 2 q (small angles): H_q = Dᵀ H D with D = diag(1, 1, 1, 2, 2, 2).
  Eigen::Matrix<double, 6, 1> d;
  d << 1, 1, 1, 2, 2, 2;
  h = d.asDiagonal() * h * d.asDiagonal();
  return 0.5 * (h + h.transpose());
}

PairResult MatchPair(const features::Keyframe& from, const features::Keyframe& to,
                     const PairOptions& options) {
  PairResult r;
  r.from = from.node_id;
  r.to = to.node_id;
  // Only keypoints with 3D points take part.
  std::vector<Descriptor> q, t;
  std::vector<int> q_index, t_index;
  for (size_t i = 0; i < to.descriptors.size(); ++i) {
    if (to.valid[i]) {
      q.push_back(to.descriptors[i]);
      q_index.push_back(static_cast<int>(i));
    }
  }
  for (size_t i = 0; i < from.descriptors.size(); ++i) {
    if (from.valid[i]) {
      t.push_back(from.descriptors[i]);
      t_index.push_back(static_cast<int>(i));
    }
  }
  const auto matches = MatchDescriptors(q, t, options.descriptor);
  std::vector<Eigen::Vector3d> b, a;
  for (const auto& m : matches) {
    b.push_back(to.points[q_index[m.query]].cast<double>());
    a.push_back(from.points[t_index[m.train]].cast<double>());
  }
  r.matches = static_cast<int>(matches.size());
  if (r.matches < options.min_inliers) {
    r.reason = "refused: " + std::to_string(r.matches) + " matches with depth, fewer than " +
               std::to_string(options.min_inliers);
    return r;
  }
  RansacOptions ro;
  ro.inlier_threshold_m = options.inlier_threshold_m;
  ro.max_iterations = options.ransac_iterations;
  ro.min_inliers = options.min_inliers;
  ro.seed = options.seed ^ (static_cast<uint64_t>(from.node_id) * 0x9e3779b97f4a7c15ULL +
                            static_cast<uint64_t>(to.node_id));
  const auto fit = RansacRigid(b, a, ro);
  r.inliers = static_cast<int>(fit.inliers.size());
  if (!fit.success) {
    r.reason = "refused: RANSAC found " + std::to_string(r.inliers) + " inliers of " +
               std::to_string(r.matches) + ", fewer than " + std::to_string(options.min_inliers);
    return r;
  }
  r.rmse_m = fit.rmse_m;
  r.from_from_to = fit.a_from_b;
  const double ratio = static_cast<double>(r.inliers) / r.matches;
  if (ratio < options.min_inlier_ratio) {
    r.reason = "refused: inlier ratio " + Format("%.3f", ratio) + " below " +
               Format("%.3f", options.min_inlier_ratio);
    return r;
  }
  const double dt = fit.a_from_b.translation().norm(), dr = RotationAngle(fit.a_from_b);
  if (dt > options.max_translation_m || dr > options.max_rotation_rad) {
    r.reason = "refused: implausible motion " + Format("%.3f m, %.3f rad", dt, dr);
    return r;
  }
  std::vector<Eigen::Vector3d> inlier_b;
  for (int i : fit.inliers) inlier_b.push_back(b[i]);
  r.information = FitInformation(inlier_b, fit.a_from_b, fit.rmse_m, options);
  r.accepted = true;
  r.reason = "accepted: " + std::to_string(r.inliers) + " inliers of " + std::to_string(r.matches) +
             " matches, rmse " + Format("%.4f m", r.rmse_m);
  return r;
}

void RefinePair(const IcpCloud& from, const IcpCloud& to, const PairOptions& options,
                PairResult* pair) {
  const auto icp = RefineIcp(from, to, pair->from_from_to, options.icp_options);
  pair->icp_rmse_m = icp.rmse_m;
  pair->icp_overlap = icp.overlap;
  if (!icp.success) {
    pair->reason += "; ICP not used (overlap " + Format("%.2f", icp.overlap) + ")";
    return;
  }
  const Eigen::Isometry3d change = pair->from_from_to.inverse() * icp.a_from_b;
  if (change.translation().norm() > options.icp_max_change_m ||
      RotationAngle(change) > options.icp_max_change_rad) {
    pair->reason += "; ICP not used (moved RANSAC's answer " +
                    Format("%.3f m, %.3f rad)", change.translation().norm(), RotationAngle(change));
    return;
  }
  pair->from_from_to = icp.a_from_b;
  pair->information = options.icp_information_scale * icp.information;
  pair->icp_refined = true;
  pair->reason += "; ICP refined (rmse " + Format("%.4f m, overlap %.2f)", icp.rmse_m, icp.overlap);
}

}  // namespace strata::visual
