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

std::vector<uint8_t> PointNeighbours::StatisticalInliers(int k, double std_mul, int threads) const {
  const size_t n = tree_->cloud->size();
  std::vector<uint8_t> keep(n, 1);
  if (n <= static_cast<size_t>(k)) return keep;
  // pcl::StatisticalOutlierRemoval::applyFilterIndices (PCL 1.13) on a dense cloud: the mean
  // distance to the k neighbours after the point itself, in float; then the mean and standard
  // deviation of those in double, summed in point order.
  std::vector<float> distances(n, 0.0f);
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
  // The k nearest kept points among the nearest of all: a few more are asked for than the
  // removed share needs, and more again for the rare point with many removed neighbours.
  const int removed = static_cast<int>(all.size() - kept.size());
  const int first_ask = std::min<int>(
      k + 4 +
          static_cast<int>(static_cast<int64_t>(k) * removed / static_cast<int64_t>(all.size())),
      static_cast<int>(all.size()));
  const size_t chunks = (kept.size() + kChunk - 1) / kChunk;
  ParallelFor(chunks, threads, [&](size_t c) {
    std::vector<size_t> nn;
    std::vector<float> d2;
    pcl::Indices neighbours;
    const size_t first = c * kChunk, count = std::min(kept.size(), first + kChunk) - first;
    // Queries are by point, and the kept points of a chunk lie between its first and last.
    const size_t lo = kept[first], hi = kept[first + count - 1] + 1;
    const size_t ask = static_cast<size_t>(first_ask);
    tree_->Knn(lo, hi - lo, ask, &nn, &d2);
    const size_t asked = std::min(ask, all.size());
    for (size_t j = first; j < first + count; ++j) {
      const int i = kept[j];
      neighbours.clear();
      for (size_t m = 0; m < asked; ++m) {
        const int q = static_cast<int>(nn[(i - lo) * asked + m]);
        if (slot[q] < 0) continue;
        neighbours.push_back(q);
        if (static_cast<int>(neighbours.size()) == k) break;
      }
      // The rare point with more removed neighbours than asked for: ask again, for more.
      for (size_t more = 2 * asked; static_cast<int>(neighbours.size()) < k && asked < all.size();
           more *= 2) {
        std::vector<size_t> nn2;
        std::vector<float> d22;
        tree_->Knn(i, 1, more, &nn2, &d22);
        neighbours.clear();
        for (const size_t q : nn2) {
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
