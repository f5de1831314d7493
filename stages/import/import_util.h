#pragma once
// Small helpers shared by the importers.
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "types/pose2.h"

namespace strata::import {

// The planar pose as an SE(3) pose (z = 0, rotation about z).
Eigen::Isometry3d Pose3FromPose2(const Pose2& p);

// Throws UsageError unless `value` is one of `allowed`.
void CheckChoice(const std::string& value, const std::vector<std::string>& allowed,
                 const char* option);

}  // namespace strata::import
