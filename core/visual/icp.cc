#include "core/visual/icp.h"

#include "core/geometry/skew.h"

#include <cmath>

#include <pcl/features/normal_3d.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>
#include <pcl/search/kdtree.h>
// The k-d trees (PCL's KdTreeFLANN and the search::KdTree over it, which GICP queries once per
// point and iteration) are instantiated here, from their headers, instead of taken from
// libpcl_*.so: Debian builds those with OpenMP, and FLANN's knnSearch opens an OpenMP parallel
// region for every single query (num_threads(cores), cores = 1), which cost the cabinet's 81 GICP
// pairs 22 s of kernel time in futex calls and 10 s in libgomp. This file is compiled without
// OpenMP, so FLANN's pragmas are ignored; the search is the same serial code, the same results.
#include <pcl/kdtree/impl/kdtree_flann.hpp>
#include <pcl/search/impl/kdtree.hpp>

namespace strata::visual {
namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

Cloud::Ptr Subsample(const std::vector<Eigen::Vector3f>& points, double voxel_m) {
  Cloud::Ptr cloud(new Cloud);
  cloud->reserve(points.size());
  for (const auto& p : points) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  if (voxel_m <= 0) return cloud;
  Cloud::Ptr out(new Cloud);
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud(cloud);
  const float v = static_cast<float>(voxel_m);
  grid.setLeafSize(v, v, v);
  grid.filter(*out);
  return out;
}

}  // namespace

IcpResult RefineIcp(const std::vector<Eigen::Vector3f>& a, const std::vector<Eigen::Vector3f>& b,
                    const Eigen::Isometry3d& a_from_b_guess, const IcpOptions& options) {
  IcpResult result;
  result.a_from_b = a_from_b_guess;
  const Cloud::Ptr target = Subsample(a, options.voxel_m);
  const Cloud::Ptr source = Subsample(b, options.voxel_m);
  if (target->size() < 50 || source->size() < 50) return result;
  pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> gicp;
  gicp.setInputSource(source);
  gicp.setInputTarget(target);
  gicp.setMaxCorrespondenceDistance(options.max_correspondence_m);
  gicp.setMaximumIterations(options.max_iterations);
  gicp.setTransformationEpsilon(1e-8);
  gicp.setEuclideanFitnessEpsilon(1e-8);
  Cloud aligned;
  gicp.align(aligned, a_from_b_guess.matrix().cast<float>());
  if (!gicp.hasConverged()) return result;
  Eigen::Matrix4d m = gicp.getFinalTransformation().cast<double>();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  // Re-orthonormalise the float result.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m.topLeftCorner<3, 3>(),
                                        Eigen::ComputeFullU | Eigen::ComputeFullV);
  t.linear() = svd.matrixU() * svd.matrixV().transpose();
  t.translation() = m.topRightCorner<3, 1>();
  // Point-to-plane residuals against the target's normals.
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  ne.setInputCloud(target);
  ne.setSearchMethod(tree);
  ne.setKSearch(10);
  pcl::PointCloud<pcl::Normal> normals;
  ne.compute(normals);
  pcl::KdTreeFLANN<pcl::PointXYZ> kd;
  kd.setInputCloud(target);
  std::vector<int> idx(1);
  std::vector<float> d2(1);
  const double max_sq = options.max_correspondence_m * options.max_correspondence_m;
  Matrix6d h = Matrix6d::Zero();
  double sum_sq = 0;
  int n = 0;
  for (const auto& sp : source->points) {
    const Eigen::Vector3d pb(sp.x, sp.y, sp.z);
    const Eigen::Vector3d pa = t * pb;
    pcl::PointXYZ query(static_cast<float>(pa.x()), static_cast<float>(pa.y()),
                        static_cast<float>(pa.z()));
    if (kd.nearestKSearch(query, 1, idx, d2) < 1 || d2[0] > max_sq) continue;
    const auto& nn = normals.points[idx[0]];
    if (!std::isfinite(nn.normal_x)) continue;
    const Eigen::Vector3d normal(nn.normal_x, nn.normal_y, nn.normal_z);
    const auto& q = target->points[idx[0]];
    const double r = normal.dot(pa - Eigen::Vector3d(q.x, q.y, q.z));
    const Eigen::Vector3d nb = t.linear().transpose() * normal;
    Eigen::Matrix<double, 1, 6> j;
    j.leftCols<3>() = nb.transpose();
    j.rightCols<3>() = (-nb.transpose() * Skew(pb));
    h += j.transpose() * j;
    sum_sq += r * r;
    ++n;
  }
  result.correspondences = n;
  result.overlap = static_cast<double>(n) / static_cast<double>(source->size());
  if (n < 50) return result;
  result.rmse_m = std::sqrt(sum_sq / n);
  const double sigma = std::max(result.rmse_m, options.sigma_floor_m);
  h /= sigma * sigma;
  Eigen::Matrix<double, 6, 1> d;
  d << 1, 1, 1, 2, 2, 2;
  result.information = d.asDiagonal() * h * d.asDiagonal();
  result.information = 0.5 * (result.information + result.information.transpose());
  result.a_from_b = t;
  result.success = result.overlap >= options.min_overlap;
  return result;
}

}  // namespace strata::visual
