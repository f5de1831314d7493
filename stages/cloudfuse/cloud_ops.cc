#include "stages/cloudfuse/cloud_ops.h"

#include <cmath>
#include <limits>

#include <pcl/features/normal_3d.h>
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

namespace strata::cloudfuse {
namespace {

pcl::PointCloud<pcl::PointXYZ>::Ptr ToPcl(const std::vector<Eigen::Vector3f>& points) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->reserve(points.size());
  for (const auto& p : points) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  return cloud;
}

}  // namespace

std::vector<uint8_t> StatisticalInliers(const std::vector<Eigen::Vector3f>& points, int k,
                                        double std_mul) {
  std::vector<uint8_t> keep(points.size(), 0);
  if (points.size() <= static_cast<size_t>(k)) {
    std::fill(keep.begin(), keep.end(), 1);
    return keep;
  }
  const auto cloud = ToPcl(points);
  pcl::StatisticalOutlierRemoval<pcl::PointXYZ> sor;
  sor.setInputCloud(cloud);
  sor.setMeanK(k);
  sor.setStddevMulThresh(std_mul);
  pcl::Indices indices;
  sor.filter(indices);
  for (const auto i : indices) keep[i] = 1;
  return keep;
}

std::vector<Eigen::Vector3f> EstimateNormals(const std::vector<Eigen::Vector3f>& points, int k,
                                             const std::vector<Eigen::Vector3f>& viewpoints) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<Eigen::Vector3f> out(points.size(), Eigen::Vector3f(nan, nan, nan));
  if (points.size() < 3) return out;
  const auto cloud = ToPcl(points);
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  ne.setInputCloud(cloud);
  ne.setSearchMethod(tree);
  ne.setKSearch(k);
  pcl::PointCloud<pcl::Normal> normals;
  ne.compute(normals);
  for (size_t i = 0; i < points.size(); ++i) {
    const auto& n = normals.points[i];
    if (!std::isfinite(n.normal_x)) continue;
    Eigen::Vector3f v(n.normal_x, n.normal_y, n.normal_z);
    if (i < viewpoints.size() && v.dot(viewpoints[i] - points[i]) < 0) v = -v;
    out[i] = v.normalized();
  }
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
