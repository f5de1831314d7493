#pragma once
// The wheelchair's true motion: a unicycle driven through the route's waypoints by a heading
// controller with speed, yaw-rate and acceleration limits (so velocities are continuous), with
// full turns in place where the route asks. Integrated at 1 kHz, sampled at 100 Hz; the poses
// at sensor stamps are interpolated from the samples.
#include <vector>

#include "stages/sim/world.h"
#include "types/pose2.h"

namespace strata::sim {

struct MotionSample {
  double stamp = 0.0;
  Pose2 map_from_base;
  double speed_mps = 0.0;
  double yaw_rate_radps = 0.0;
};

class Trajectory {
 public:
  // Drives the route from world.start; stops when the last waypoint is reached and the chair is
  // at rest, or at min(world.max_duration_s, max_duration_s).
  Trajectory(const World& world, double max_duration_s);
  double duration() const { return samples_.back().stamp; }
  // Interpolated true pose at `stamp` (clamped to the trajectory's time span).
  Pose2 PoseAt(double stamp) const;
  const std::vector<MotionSample>& samples() const { return samples_; }
  static constexpr double kSamplePeriod = 0.01;

 private:
  std::vector<MotionSample> samples_;
};

}  // namespace strata::sim
