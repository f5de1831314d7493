#pragma once
// The obstacle points of a labelled cloud (bundle cloud.pcd: x y z rgb label, with the labels of
// formats/cloud). PCL stays inside cloud_points.cc.
#include <cstdint>
#include <filesystem>
#include <vector>

#include <Eigen/Core>

#include "formats/cloud/cloud.h"

namespace strata::route {

inline constexpr uint32_t kObstacleLabel = cloud::kLabelObstacle;

// Points whose `label` field equals `obstacle_label`, in the cloud's frame. Throws Error naming the
// file when it cannot be read or lacks float x, y, z or an integer label field.
std::vector<Eigen::Vector3f> ReadObstaclePoints(const std::filesystem::path& pcd,
                                                uint32_t obstacle_label = kObstacleLabel);

}  // namespace strata::route
