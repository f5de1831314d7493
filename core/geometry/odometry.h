#pragma once
// Wheel odometry as the laser front end, the loop closer, the rasterizer and the visual-to-laser
// merge use it: the pose at any stamp, and the information of an increment under a noise model
// whose sigma grows with the motion.
#include <vector>

#include <Eigen/Core>

#include "formats/log/log.h"
#include "types/pose2.h"

namespace strata::geometry {

// Sigma of an odometry increment: max(floor, per-metre * distance [+ per-radian * |yaw|]).
struct OdometryNoise {
  double trans_per_m = 0.05;   // translation sigma per metre travelled
  double rot_per_rad = 0.05;   // rotation sigma per radian turned
  double rot_per_m = 0.01;     // rotation sigma per metre travelled, rad/m
  double min_trans_m = 0.005;  // translation sigma floor, metres
  double min_rot_rad = 0.002;  // rotation sigma floor, radians
};

// Wheel odometry at `stamp`, linearly interpolated (yaw on the circle); clamped at the ends.
Pose2 OdometryAt(const std::vector<log::OdometrySample>& odometry, double stamp);

// Information (x, y, yaw) of the odometry increment `delta` under `noise`.
Eigen::Matrix3d OdometryInformation(const Pose2& delta, const OdometryNoise& noise);

}  // namespace strata::geometry
