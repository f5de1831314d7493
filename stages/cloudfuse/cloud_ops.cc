#include "stages/cloudfuse/cloud_ops.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <pcl/common/centroid.h>
#include <pcl/features/normal_3d.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_types.h>
#include <flann/flann.hpp>

#include "common/parallel.h"

namespace strata::cloudfuse {
namespace {

pcl::PointCloud<pcl::PointXYZ>::Ptr ToPcl(const std::vector<Eigen::Vector3f>& points) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->reserve(points.size());
  for (const auto& p : points) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  return cloud;
}

// Points per ParallelFor job: enough to amortise the hand-out, small enough to balance.
constexpr size_t kChunk = 2048;

}  // namespace

// FLANN's single k-d tree with leaf size 15 and exact sorted k-nearest search over x y z: what
// pcl::KdTreeFLANN (under pcl::search::KdTree) builds and asks, called on a whole chunk of
// queries at once. Per single query, as PCL calls it, FLANN opens an OpenMP region, which cost
// as much as the search itself (perf on the ward).
struct PointNeighbours::Tree {
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud;
  std::vector<float> xyz;
  std::unique_ptr<flann::Index<flann::L2_Simple<float>>> index;
  // The k (at most the point count) nearest points of points [first, first + count), row by
  // row: indices[r * k + j], distances squared likewise.
  void Knn(size_t first, size_t count, size_t k, std::vector<size_t>* indices,
           std::vector<float>* distances) const {
    k = std::min(k, cloud->size());
    indices->resize(count * k);
    distances->resize(count * k);
    if (k == 0 || count == 0) return;
    const flann::Matrix<float> queries(const_cast<float*>(xyz.data()) + 3 * first, count, 3);
    flann::Matrix<size_t> i(indices->data(), count, k);
    flann::Matrix<float> d(distances->data(), count, k);
    index->knnSearch(queries, i, d, k, flann::SearchParams(-1, 0.0f, true));
  }
};

PointNeighbours::PointNeighbours(const std::vector<Eigen::Vector3f>& points)
    : tree_(std::make_unique<Tree>()) {
  tree_->cloud = ToPcl(points);
  tree_->xyz.reserve(3 * points.size());
  for (const auto& p : points) tree_->xyz.insert(tree_->xyz.end(), {p.x(), p.y(), p.z()});
  if (points.empty()) return;
  tree_->index = std::make_unique<flann::Index<flann::L2_Simple<float>>>(
      flann::Matrix<float>(tree_->xyz.data(), points.size(), 3),
      flann::KDTreeSingleIndexParams(15));
  tree_->index->buildIndex();
}

PointNeighbours::~PointNeighbours() = default;

std::vector<uint8_t> PointNeighbours::StatisticalInliers(int k, double std_mul, int threads) {
  const size_t n = tree_->cloud->size();
  std::vector<uint8_t> keep(n, 1);
  if (n <= static_cast<size_t>(k)) return keep;
  // pcl::StatisticalOutlierRemoval::applyFilterIndices (PCL 1.13) on a dense cloud: the mean
  // distance to the k neighbours after the point itself, in float; then the mean and standard
  // deviation of those in double, summed in point order.
  std::vector<float> distances(n, 0.0f);
  nearest_k_ = static_cast<size_t>(k) + 1;
  nearest_.assign(n * nearest_k_, 0);
  const size_t chunks = (n + kChunk - 1) / kChunk;
  ParallelFor(chunks, threads, [&](size_t c) {
    std::vector<size_t> nn;
    std::vector<float> d2;
    const size_t first = c * kChunk, count = std::min(n, first + kChunk) - first;
    tree_->Knn(first, count, k + 1, &nn, &d2);
    for (size_t r = 0; r < count; ++r) {
      double sum = 0.0;
      for (int j = 1; j < k + 1; ++j) sum += std::sqrt(d2[r * (k + 1) + j]);
      distances[first + r] = static_cast<float>(sum / k);
      for (int j = 0; j < k + 1; ++j) {
        nearest_[(first + r) * (k + 1) + j] = static_cast<uint32_t>(nn[r * (k + 1) + j]);
      }
    }
  });
  double sum = 0, sq_sum = 0;
  for (const float d : distances) {
    sum += d;
    sq_sum += d * d;
  }
  const double valid = static_cast<double>(n);
  const double mean = sum / valid;
  const double variance = (sq_sum - sum * sum / valid) / (valid - 1);
  const double threshold = mean + std_mul * std::sqrt(variance);
  for (size_t i = 0; i < n; ++i) keep[i] = distances[i] > threshold ? 0 : 1;
  return keep;
}

std::vector<Eigen::Vector3f> PointNeighbours::KeptNormals(
    const std::vector<uint8_t>& keep, int k, const std::vector<Eigen::Vector3f>& kept_viewpoints,
    int threads) const {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const pcl::PointCloud<pcl::PointXYZ>& all = *tree_->cloud;
  // Kept point j is all[kept[j]]; slot[i] is the kept index of point i (-1: removed).
  std::vector<int> kept, slot(all.size(), -1);
  for (size_t i = 0; i < all.size(); ++i) {
    if (!keep[i]) continue;
    slot[i] = static_cast<int>(kept.size());
    kept.push_back(static_cast<int>(i));
  }
  std::vector<Eigen::Vector3f> out(kept.size(), Eigen::Vector3f(nan, nan, nan));
  if (kept.size() < 3) return out;
  // The k nearest kept points: those of the outlier removal's nearest of all that were kept,
  // when k of them were (all but a few points); else asked of the tree again, for more.
  const size_t asked_first = std::min<size_t>(2 * static_cast<size_t>(k) + 8, all.size());
  const size_t chunks = (kept.size() + kChunk - 1) / kChunk;
  ParallelFor(chunks, threads, [&](size_t c) {
    pcl::Indices neighbours;
    const size_t first = c * kChunk, count = std::min(kept.size(), first + kChunk) - first;
    for (size_t j = first; j < first + count; ++j) {
      const int i = kept[j];
      neighbours.clear();
      if (nearest_k_ > 0) {
        const uint32_t* row = &nearest_[static_cast<size_t>(i) * nearest_k_];
        for (size_t m = 0; m < nearest_k_ && static_cast<int>(neighbours.size()) < k; ++m) {
          if (slot[row[m]] >= 0) neighbours.push_back(static_cast<int>(row[m]));
        }
      }
      for (size_t more = asked_first; static_cast<int>(neighbours.size()) < k; more *= 2) {
        std::vector<size_t> nn;
        std::vector<float> d2;
        tree_->Knn(i, 1, more, &nn, &d2);
        neighbours.clear();
        for (const size_t q : nn) {
          if (slot[q] < 0) continue;
          neighbours.push_back(static_cast<int>(q));
          if (static_cast<int>(neighbours.size()) == k) break;
        }
        if (more >= all.size()) break;
      }
      // pcl::NormalEstimation::computePointNormal, then its flip towards its default viewpoint
      // (the origin), then ours towards the sensor.
      Eigen::Matrix3f covariance;
      Eigen::Vector4f centroid;
      if (neighbours.size() < 3 ||
          pcl::computeMeanAndCovarianceMatrix(all, neighbours, covariance, centroid) == 0) {
        continue;
      }
      float nx, ny, nz, curvature;
      pcl::solvePlaneParameters(covariance, nx, ny, nz, curvature);
      if (!std::isfinite(nx)) continue;
      pcl::flipNormalTowardsViewpoint(all[i], 0.0f, 0.0f, 0.0f, nx, ny, nz);
      Eigen::Vector3f v(nx, ny, nz);
      const Eigen::Vector3f p(all[i].x, all[i].y, all[i].z);
      if (j < kept_viewpoints.size() && v.dot(kept_viewpoints[j] - p) < 0) v = -v;
      out[j] = v.normalized();
    }
  });
  return out;
}

size_t PclVoxelGridCount(const std::vector<Eigen::Vector3f>& points, float leaf_m) {
  const auto cloud = ToPcl(points);
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud(cloud);
  grid.setLeafSize(leaf_m, leaf_m, leaf_m);
  pcl::PointCloud<pcl::PointXYZ> out;
  grid.filter(out);
  return out.size();
}

}  // namespace strata::cloudfuse
