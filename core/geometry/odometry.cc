#include "core/geometry/odometry.h"

#include <algorithm>
#include <cmath>

namespace strata::geometry {

Pose2 OdometryAt(const std::vector<log::OdometrySample>& odometry, double stamp) {
  if (odometry.empty()) return {};
  if (stamp <= odometry.front().stamp) return odometry.front().odom_from_base;
  if (stamp >= odometry.back().stamp) return odometry.back().odom_from_base;
  const auto it =
      std::lower_bound(odometry.begin(), odometry.end(), stamp,
                       [](const log::OdometrySample& s, double t) { return s.stamp < t; });
  const log::OdometrySample& b = *it;
  if (b.stamp == stamp) return b.odom_from_base;
  const log::OdometrySample& a = *(it - 1);
  const double f = (stamp - a.stamp) / (b.stamp - a.stamp);
  const Pose2& pa = a.odom_from_base;
  const Pose2& pb = b.odom_from_base;
  return {pa.x + f * (pb.x - pa.x), pa.y + f * (pb.y - pa.y),
          NormalizeAngle(pa.yaw + f * NormalizeAngle(pb.yaw - pa.yaw))};
}

Eigen::Matrix3d OdometryInformation(const Pose2& delta, const OdometryNoise& noise) {
  const double d = std::hypot(delta.x, delta.y);
  const double st = std::max(noise.min_trans_m, noise.trans_per_m * d);
  const double sr =
      std::max(noise.min_rot_rad, noise.rot_per_rad * std::abs(delta.yaw) + noise.rot_per_m * d);
  Eigen::Matrix3d info = Eigen::Matrix3d::Zero();
  info(0, 0) = info(1, 1) = 1.0 / (st * st);
  info(2, 2) = 1.0 / (sr * sr);
  return info;
}

void OdometryScale::Add(const Pose2& scan_step, const Pose2& odom_step) {
  cross_ += scan_step.x * odom_step.x + scan_step.y * odom_step.y;
  squared_ += odom_step.x * odom_step.x + odom_step.y * odom_step.y;
  evidence_m_ += std::hypot(odom_step.x, odom_step.y);
}

double OdometryScale::Scale() const {
  return std::clamp((cross_ + prior_m2_) / (squared_ + prior_m2_), kMin, kMax);
}

Pose2 ScaledTranslation(const Pose2& delta, double scale) {
  return {delta.x * scale, delta.y * scale, delta.yaw};
}

}  // namespace strata::geometry
