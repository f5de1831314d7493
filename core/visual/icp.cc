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

using Point = pcl::PointXYZ;
using Cloud = pcl::PointCloud<Point>;
using Tree = pcl::search::KdTree<Point>;
using Gicp = pcl::GeneralizedIterativeClosestPoint<Point, Point>;

// PCL computes GICP's per-point covariances inside align(), once per pair; this exposes its own
// routine so that a cloud's covariances are computed once and handed to every pair it is in.
struct CovarianceGicp : Gicp {
  using Gicp::computeCovariances;
};

Cloud::Ptr Subsample(const Cloud::Ptr& cloud, double voxel_m) {
  if (voxel_m <= 0) return cloud;
  Cloud::Ptr out(new Cloud);
  pcl::VoxelGrid<Point> grid;
  grid.setInputCloud(cloud);
  const float v = static_cast<float>(voxel_m);
  grid.setLeafSize(v, v, v);
  grid.filter(*out);
  return out;
}

}  // namespace

struct IcpCloud::Impl {
  Cloud::Ptr points;                     // voxel-subsampled
  Tree::Ptr tree;                        // over `points`
  pcl::PointCloud<pcl::Normal> normals;  // for the point-to-plane residuals
  Gicp::MatricesVectorPtr covariances;   // GICP's, one per point
};

IcpCloud::IcpCloud(const std::vector<Eigen::Vector3f>& points, const IcpOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  Cloud::Ptr raw(new Cloud);
  raw->reserve(points.size());
  for (const auto& p : points) raw->push_back(Point(p.x(), p.y(), p.z()));
  m.points = Subsample(raw, options.voxel_m);
  if (m.points->size() < 50) return;  // too few points: RefineIcp refuses the pair
  m.tree.reset(new Tree);
  m.tree->setInputCloud(m.points);
  pcl::NormalEstimation<Point, pcl::Normal> ne;
  ne.setInputCloud(m.points);
  ne.setSearchMethod(m.tree);
  ne.setKSearch(10);
  ne.compute(m.normals);
  m.covariances.reset(new Gicp::MatricesVector);
  CovarianceGicp().computeCovariances<Point>(m.points, m.tree, *m.covariances);
}

IcpCloud::~IcpCloud() = default;
IcpCloud::IcpCloud(IcpCloud&&) noexcept = default;
IcpCloud& IcpCloud::operator=(IcpCloud&&) noexcept = default;
size_t IcpCloud::size() const { return impl_->points->size(); }

IcpResult RefineIcp(const IcpCloud& a_cloud, const IcpCloud& b_cloud,
                    const Eigen::Isometry3d& a_from_b_guess, const IcpOptions& options) {
  IcpResult result;
  result.a_from_b = a_from_b_guess;
  const IcpCloud::Impl& a = *a_cloud.impl_;
  const IcpCloud::Impl& b = *b_cloud.impl_;
  if (a.points->size() < 50 || b.points->size() < 50) return result;
  Gicp gicp;
  // The trees and covariances are the clouds' own, built once; force_no_recompute: GICP must
  // not rebuild a tree that other pairs (other threads) share.
  gicp.setSearchMethodTarget(a.tree, true);
  gicp.setSearchMethodSource(b.tree, true);
  gicp.setInputSource(b.points);
  gicp.setInputTarget(a.points);
  gicp.setSourceCovariances(b.covariances);
  gicp.setTargetCovariances(a.covariances);
  gicp.setMaxCorrespondenceDistance(options.max_correspondence_m);
  gicp.setMaximumIterations(options.max_iterations);
  gicp.setTransformationEpsilon(options.epsilon_translation_m);
  gicp.setRotationEpsilon(options.epsilon_rotation);
  gicp.setEuclideanFitnessEpsilon(1e-8);
  Cloud aligned;
  gicp.align(aligned, a_from_b_guess.matrix().cast<float>());
  if (!gicp.hasConverged()) return result;
  const Eigen::Matrix4d m = gicp.getFinalTransformation().cast<double>();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  // Re-orthonormalise the float result.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m.topLeftCorner<3, 3>(),
                                        Eigen::ComputeFullU | Eigen::ComputeFullV);
  t.linear() = svd.matrixU() * svd.matrixV().transpose();
  t.translation() = m.topRightCorner<3, 1>();
  // Point-to-plane residuals against the target's normals.
  std::vector<int> idx(1);
  std::vector<float> d2(1);
  const double max_sq = options.max_correspondence_m * options.max_correspondence_m;
  Matrix6d h = Matrix6d::Zero();
  double sum_sq = 0;
  int n = 0;
  for (const auto& sp : b.points->points) {
    const Eigen::Vector3d pb(sp.x, sp.y, sp.z);
    const Eigen::Vector3d pa = t * pb;
    Point query(static_cast<float>(pa.x()), static_cast<float>(pa.y()), static_cast<float>(pa.z()));
    if (a.tree->nearestKSearch(query, 1, idx, d2) < 1 || d2[0] > max_sq) continue;
    const auto& nn = a.normals.points[idx[0]];
    if (!std::isfinite(nn.normal_x)) continue;
    const Eigen::Vector3d normal(nn.normal_x, nn.normal_y, nn.normal_z);
    const auto& q = a.points->points[idx[0]];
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
  result.overlap = static_cast<double>(n) / static_cast<double>(b.points->size());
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

IcpResult RefineIcp(const std::vector<Eigen::Vector3f>& a, const std::vector<Eigen::Vector3f>& b,
                    const Eigen::Isometry3d& a_from_b_guess, const IcpOptions& options) {
  return RefineIcp(IcpCloud(a, options), IcpCloud(b, options), a_from_b_guess, options);
}

}  // namespace strata::visual
