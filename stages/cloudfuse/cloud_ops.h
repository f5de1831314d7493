#pragma once
// PCL point-cloud operations used by cloudfuse, behind a small header (PCL is compiled only in
// cloud_ops.cc).
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

namespace strata::cloudfuse {

// One k-d tree (PCL's KdTreeFLANN, exact) over the fused points, for both the outlier removal
// and the normals, queried on `threads` threads (common/parallel.h). Each point's result is
// computed alone and the one global statistic is summed in point order, so the results never
// depend on the thread count.
class PointNeighbours {
 public:
  explicit PointNeighbours(const std::vector<Eigen::Vector3f>& points);
  ~PointNeighbours();
  PointNeighbours(const PointNeighbours&) = delete;
  PointNeighbours& operator=(const PointNeighbours&) = delete;

  // Statistical outlier removal, pcl::StatisticalOutlierRemoval's computation: 1 for points
  // whose mean distance to their k nearest neighbours is within mean + std_mul · stddev of
  // those means over all points, else 0.
  // Keeps each point's k + 1 nearest (itself first) for KeptNormals: 4 (k + 1) bytes a point.
  std::vector<uint8_t> StatisticalInliers(int k, double std_mul, int threads);
  // Unit normals of the points with keep[i] = 1 (in their order), as pcl::NormalEstimation
  // computes them on the kept points alone: the plane of the k nearest kept points (the kept
  // ones among the outlier removal's nearest, when k of them are; else found in this tree of
  // all points, the removed ones skipped), oriented towards kept_viewpoints[j] (the sensor that
  // saw kept point j); NaN where undefined. One search per point for both steps, not two.
  std::vector<Eigen::Vector3f> KeptNormals(const std::vector<uint8_t>& keep, int k,
                                           const std::vector<Eigen::Vector3f>& kept_viewpoints,
                                           int threads) const;

 private:
  struct Tree;
  std::unique_ptr<Tree> tree_;
  size_t nearest_k_ = 0;           // neighbours kept per point by StatisticalInliers
  std::vector<uint32_t> nearest_;  // point i's: [i * nearest_k_, (i + 1) * nearest_k_)
};

// pcl::VoxelGrid on the points (the benchmark baseline): the number of output points.
size_t PclVoxelGridCount(const std::vector<Eigen::Vector3f>& points, float leaf_m);

}  // namespace strata::cloudfuse
