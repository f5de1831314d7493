#pragma once
// Comparing estimates with a ground truth: a trajectory sampled at any stamp, and the true
// revisits of a route (the places a loop closer should find), as the scorers and the audits of
// strata-eval and strata-loopclose need them.
#include <cstddef>
#include <numbers>
#include <optional>
#include <vector>

#include <Eigen/Geometry>

#include "formats/trajectory/tum.h"
#include "types/pose2.h"

namespace strata::truth {

// The pose of `trajectory` at `stamp`, interpolated linearly between its two neighbouring poses
// (rotation by slerp; a front end's keyframes are a few tenths of a metre or radian apart, so the
// chord is within millimetres of the path). Empty outside its stamps.
std::optional<Eigen::Isometry3d> PoseAt(const trajectory::Trajectory& trajectory, double stamp);

// The planar part of a pose (x, y and the yaw of its rotation).
Pose2 PlanarPose(const Eigen::Isometry3d& pose);

struct RevisitOptions {
  double max_distance_m = 1.0;                // same place: within this distance...
  double max_yaw_rad = std::numbers::pi / 6;  // ...and this heading difference...
  double min_travel_m = 10.0;                 // ...after more than this much travel
};

struct Revisit {
  size_t pose = 0;     // index of the revisiting pose
  size_t earlier = 0;  // the nearest earlier pose of the same place
  double distance_m = 0.0;
  double yaw_rad = 0.0;  // |heading difference|
};

// Every pose of `poses` (in travel order) that comes back to an earlier one: within
// max_distance_m and max_yaw_rad of it, with more than min_travel_m of travel (along `poses`)
// between the two; with the nearest such earlier pose.
std::vector<Revisit> FindRevisits(const std::vector<Pose2>& poses, const RevisitOptions& options);

}  // namespace strata::truth
