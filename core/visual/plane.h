#pragma once
// RANSAC plane detection in a point cloud, for the floor under an RGB-D camera: 3-point samples
// (SplitMix64, so a pure function of the seed), planes whose normal is within a cone around an
// expected axis, the largest inlier set refined by least squares (the smallest principal axis
// of the inliers).
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace strata::visual {

struct PlaneOptions {
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // expected normal direction (unit)
  double max_angle_rad = 0.44;                      // normal within this of ±axis (25°)
  double inlier_threshold_m = 0.02;                 // point-to-plane distance of an inlier
  int iterations = 300;                             // samples drawn
  uint64_t seed = 1;
};

struct Plane {
  bool found = false;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit, on the side of +axis
  double offset = 0.0;                                // normal · p + offset = 0 on the plane
  std::vector<int> inliers;                           // indices into the input, increasing
};

// The plane with the most inliers among `points` whose `used` flag is 0 (all when `used` is
// empty); found = false when fewer than 3 points or no sample gives a plane within the cone.
Plane FitPlaneRansac(const std::vector<Eigen::Vector3f>& points, const PlaneOptions& options,
                     const std::vector<uint8_t>& used = {});

}  // namespace strata::visual
