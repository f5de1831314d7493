#pragma once
// SE(2) poses. A Pose2 `a_from_b` maps points in frame b into frame a:
//   p_a = R(yaw) * p_b + (x, y).
// Composition follows the names: a_from_c = a_from_b * b_from_c.
#include <cmath>
#include <numbers>

#include <Eigen/Core>

namespace strata {

// Wraps an angle to [-pi, pi).
inline double NormalizeAngle(double angle_rad) {
  angle_rad = std::fmod(angle_rad + std::numbers::pi, 2.0 * std::numbers::pi);
  if (angle_rad < 0.0) angle_rad += 2.0 * std::numbers::pi;
  return angle_rad - std::numbers::pi;
}

struct Pose2 {
  double x = 0.0;
  double y = 0.0;
  double yaw = 0.0;  // radians

  Pose2 operator*(const Pose2& b) const {
    const double c = std::cos(yaw), s = std::sin(yaw);
    return {x + c * b.x - s * b.y, y + s * b.x + c * b.y, NormalizeAngle(yaw + b.yaw)};
  }
  Pose2 Inverse() const {
    const double c = std::cos(yaw), s = std::sin(yaw);
    return {-c * x - s * y, s * x - c * y, NormalizeAngle(-yaw)};
  }
  Eigen::Vector2d operator*(const Eigen::Vector2d& p) const {
    const double c = std::cos(yaw), s = std::sin(yaw);
    return {x + c * p.x() - s * p.y(), y + s * p.x() + c * p.y()};
  }
  Eigen::Vector2d translation() const { return {x, y}; }
};

// The motion from `a` to `b` expressed in a's frame: a.Inverse() * b.
inline Pose2 Between(const Pose2& a, const Pose2& b) { return a.Inverse() * b; }

}  // namespace strata
