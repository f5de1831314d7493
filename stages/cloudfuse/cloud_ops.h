#pragma once
// PCL point-cloud operations used by cloudfuse, behind a small header (PCL is compiled only in
// cloud_ops.cc).
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace strata::cloudfuse {

// Statistical outlier removal (pcl::StatisticalOutlierRemoval): 1 for points whose mean
// distance to their k nearest neighbours is within mean + std_mul · stddev, else 0.
std::vector<uint8_t> StatisticalInliers(const std::vector<Eigen::Vector3f>& points, int k,
                                        double std_mul);
// Unit normals (pcl::NormalEstimation, k nearest neighbours), oriented towards `viewpoints[i]`
// (the sensor that saw point i); NaN where undefined.
std::vector<Eigen::Vector3f> EstimateNormals(const std::vector<Eigen::Vector3f>& points, int k,
                                             const std::vector<Eigen::Vector3f>& viewpoints);
// pcl::VoxelGrid on the points (the benchmark baseline): the number of output points.
size_t PclVoxelGridCount(const std::vector<Eigen::Vector3f>& points, float leaf_m);

}  // namespace strata::cloudfuse
