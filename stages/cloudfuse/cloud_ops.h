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
  std::vector<uint8_t> StatisticalInliers(int k, double std_mul, int threads) const;
  // Unit normals of the points with keep[i] = 1 (in their order), as pcl::NormalEstimation
  // computes them on the kept points alone: the plane of the k nearest kept points (found in
  // this tree of all points, the removed ones skipped), oriented towards kept_viewpoints[j]
  // (the sensor that saw kept point j); NaN where undefined.
  std::vector<Eigen::Vector3f> KeptNormals(const std::vector<uint8_t>& keep, int k,
                                           const std::vector<Eigen::Vector3f>& kept_viewpoints,
                                           int threads) const;

 private:
  struct Tree;
  std::unique_ptr<Tree> tree_;
};

// pcl::VoxelGrid on the points (the benchmark baseline): the number of output points.
size_t PclVoxelGridCount(const std::vector<Eigen::Vector3f>& points, float leaf_m);

}  // namespace strata::cloudfuse
