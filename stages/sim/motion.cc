#include "stages/sim/motion.h"

#include <algorithm>
#include <cmath>

namespace strata::sim {

namespace {

double Approach(double value, double target, double max_step) {
  return value + std::clamp(target - value, -max_step, max_step);
}

}  // namespace

Trajectory::Trajectory(const World& world, double max_duration_s) {
  const MotionLimits& m = world.motion;
  const double limit_s = std::min(world.max_duration_s, max_duration_s);
  constexpr double kDt = 0.001;  // integration step
  constexpr int kSubsteps = 10;  // samples every 10 steps (100 Hz)
  Pose2 pose = world.start;
  double v = 0.0, w = 0.0;
  size_t next = 0;
  bool turning = false;
  double turn_left = 0.0;  // signed angle still to turn in place
  samples_.push_back({0.0, pose, 0.0, 0.0});
  for (int64_t step = 1;; ++step) {
    const double t = step * kDt;
    double v_target = 0.0, w_target = 0.0;
    const bool done = next >= world.route.size();
    if (done) {
      // Come to rest.
    } else if (turning) {
      const double profile = std::sqrt(2.0 * m.max_yaw_accel_radps2 * std::abs(turn_left));
      w_target = std::copysign(std::min(m.turn_yaw_rate_radps, profile), turn_left);
      if (std::abs(turn_left) < 1e-3) {
        turning = false;
        ++next;
      }
    } else {
      const Waypoint& wp = world.route[next];
      const Eigen::Vector2d to = wp.position - pose.translation();
      const double dist = to.norm();
      const double heading_error = NormalizeAngle(std::atan2(to.y(), to.x()) - pose.yaw);
      const bool reached = wp.stop ? dist < 0.03 : dist < m.waypoint_radius_m;
      if (reached) {
        if (wp.turn_rad != 0.0) {
          turning = true;
          turn_left = wp.turn_rad;
        } else {
          ++next;
        }
      } else {
        // Speed: slower the further the heading is off; braking profile towards a stop.
        const double alignment = std::max(0.0, std::cos(heading_error));
        v_target = m.max_speed_mps * alignment * alignment * alignment;
        if (std::abs(heading_error) > 1.0) v_target = 0.0;
        if (wp.stop) {
          v_target =
              std::min(v_target, std::max(0.04, std::sqrt(2.0 * 0.8 * m.max_accel_mps2 * dist)));
          if (dist < 0.15) v_target = std::min(v_target, dist);
        }
        const double profile =
            std::sqrt(2.0 * 0.8 * m.max_yaw_accel_radps2 * std::abs(heading_error));
        w_target =
            std::copysign(std::min({m.max_yaw_rate_radps, 2.0 * std::abs(heading_error), profile}),
                          heading_error);
      }
    }
    v = Approach(v, v_target, m.max_accel_mps2 * kDt);
    w = Approach(w, w_target, m.max_yaw_accel_radps2 * kDt);
    const double yaw_mid = pose.yaw + 0.5 * w * kDt;
    pose.x += v * std::cos(yaw_mid) * kDt;
    pose.y += v * std::sin(yaw_mid) * kDt;
    pose.yaw = NormalizeAngle(pose.yaw + w * kDt);
    if (turning) turn_left -= w * kDt;
    if (step % kSubsteps == 0) {
      samples_.push_back({t, pose, v, w});
      const bool at_rest = std::abs(v) < 1e-4 && std::abs(w) < 1e-4;
      if ((done && at_rest) || t >= limit_s - 1e-9) break;
    }
  }
}

Pose2 Trajectory::PoseAt(double stamp) const {
  if (stamp <= samples_.front().stamp) return samples_.front().map_from_base;
  if (stamp >= samples_.back().stamp) return samples_.back().map_from_base;
  const double f = stamp / kSamplePeriod;
  const size_t i = std::min(samples_.size() - 2, static_cast<size_t>(std::floor(f)));
  const double a = std::clamp(f - static_cast<double>(i), 0.0, 1.0);
  const Pose2& p = samples_[i].map_from_base;
  const Pose2& q = samples_[i + 1].map_from_base;
  return {p.x + a * (q.x - p.x), p.y + a * (q.y - p.y),
          NormalizeAngle(p.yaw + a * NormalizeAngle(q.yaw - p.yaw))};
}

}  // namespace strata::sim
