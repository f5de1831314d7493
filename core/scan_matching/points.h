#pragma once
// Scan points in the base frame: beams to points, deterministic thinning, rigid transforms.
#include <vector>

#include <Eigen/Core>

#include "types/pose2.h"

namespace strata::scan_matching {

using Points = std::vector<Eigen::Vector2d>;

// How beams become points (laser intrinsics and mount).
struct ScanGeometry {
  Pose2 base_from_laser;
  double angle_min_rad = 0.0;
  double angle_increment_rad = 0.0;
  double range_min_m = 0.0;
  double range_max_m = 0.0;  // readings at or beyond are "no return"
};

// Points (base frame) of the beams with range_min <= r < min(range_max, max_range_m).
Points ScanToPoints(const std::vector<float>& ranges, const ScanGeometry& geometry,
                    double max_range_m);
// Keeps the first point of each `cell_m` square (in input order): deterministic thinning.
Points VoxelFilter(const Points& points, double cell_m);
Points Transform(const Pose2& a_from_b, const Points& points_b);

}  // namespace strata::scan_matching
