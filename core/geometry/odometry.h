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

// The odometry's distance scale (wheel radius error: a distance that reads 1 % long on every
// step), estimated from displacements the scan matches measured as well: the least-squares s of
// d_scan ≈ s d_odom over their translations, with a prior of s = 1 worth `prior_m2` of squared
// length. The displacements should be long against the odometry's noise (noise in d_odom biases
// s low); strata-match gives it 1 m segments of runs of scans fixed in 2D.
class OdometryScale {
 public:
  explicit OdometryScale(double prior_m2 = 0.05) : prior_m2_(prior_m2) {}
  void Add(const Pose2& scan_step, const Pose2& odom_step);
  // The estimate, clamped to [kMin, kMax] (beyond: odometry too wrong to be rescaled).
  double Scale() const;
  // Travel (metres) of the odometry steps the estimate rests on.
  double EvidenceM() const { return evidence_m_; }
  static constexpr double kMin = 0.8, kMax = 1.25;

 private:
  double prior_m2_;
  double cross_ = 0.0;    // Σ d_scan · d_odom
  double squared_ = 0.0;  // Σ |d_odom|²
  double evidence_m_ = 0.0;
};

// `delta` with its translation multiplied by `scale`.
Pose2 ScaledTranslation(const Pose2& delta, double scale);

}  // namespace strata::geometry
