#include "core/visual/icp.h"

#include "types/skew.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include <pcl/filters/voxel_grid.h>
#include <pcl/point_types.h>

#include "common/error.h"

namespace strata::visual {
namespace {

using Point = pcl::PointXYZ;
using Cloud = pcl::PointCloud<Point>;

// Ratio of the depths that bound a band of the projective index (below): √2, so that a band
// follows from the binary exponent of depth / voxel (no logarithm per lookup).
constexpr double kBandRatio = M_SQRT2;
// Per-point covariances (Segal et al. 2009, as PCL's GICP computes them): the k nearest
// neighbours within kCovarianceRadius voxels, the covariance's smallest eigenvalue replaced by
// kGicpEpsilon and the others by 1 (a plane); fewer than kCovarianceMinNeighbours: isotropic.
constexpr int kCovarianceNeighbours = 20;  // PCL's GICP default k
constexpr double kCovarianceRadius = 2.5;  // voxels: k points on a plane sampled every voxel
constexpr int kCovarianceMinNeighbours = 5;
constexpr double kGicpEpsilon = 1e-3;  // PCL's gicp_epsilon_

}  // namespace

// The projective index of a cloud in its own camera frame (z forward). A point is looked up by
// its normalised image coordinates (x/z, y/z) in a grid whose cell is one voxel at the point's
// depth: the cloud is voxel-subsampled, so a surface seen face-on puts about one point in a cell
// at any depth. Depths are split into bands [s r^k, s r^(k+1)) (s the voxel, r = kBandRatio),
// each with its own grid of cell r^-k (one voxel at the band's near depth; up to r² points per
// cell at its far depth). A query visits the bands its depth ± the search distance overlaps and
// the (2w+1)² cells around its projection: no tree, a bounded number of candidates.
//
// Written here because no installed library does this on our data: OpenCV's rgbd odometries
// (FastICPOdometry, RgbdICPOdometry) and Open3D's RGB-D odometry associate projectively but need
// dense depth images, which the voxel-subsampled node clouds are not (re-rendered at 640x480 a
// cloud covers about one pixel in 25 at 2 m), and minimise point-to-plane residuals (less
// accurate on the cabinet than GICP's plane-to-plane: bench/results.rgbd.txt); fast_gicp and
// small_gicp (not packaged for Debian) associate by k-d tree or voxel map. The cost and solver
// below are small_gicp's GICP factor and Gauss-Newton.
class ProjectiveIndex {
 public:
  ProjectiveIndex() = default;
  ProjectiveIndex(const std::vector<Eigen::Vector3f>& points, double voxel_m) : voxel_(voxel_m) {
    struct Entry {
      int band;
      double u, v;
    };
    std::vector<Entry> entries(points.size());
    int lo = std::numeric_limits<int>::max(), hi = std::numeric_limits<int>::min();
    for (size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector3f& p = points[i];
      entries[i].band = Indexable(p) ? BandOf(p.z()) : kNone;
      if (entries[i].band == kNone) continue;
      entries[i].u = static_cast<double>(p.x()) / p.z();
      entries[i].v = static_cast<double>(p.y()) / p.z();
      lo = std::min(lo, entries[i].band);
      hi = std::max(hi, entries[i].band);
    }
    if (lo > hi) return;
    first_band_ = lo;
    bands_.resize(hi - lo + 1);
    std::vector<std::pair<double, double>> min_uv(bands_.size(), {HUGE_VAL, HUGE_VAL});
    std::vector<std::pair<double, double>> max_uv(bands_.size(), {-HUGE_VAL, -HUGE_VAL});
    for (const Entry& e : entries) {
      if (e.band == kNone) continue;
      auto& mn = min_uv[e.band - lo];
      auto& mx = max_uv[e.band - lo];
      mn = {std::min(mn.first, e.u), std::min(mn.second, e.v)};
      mx = {std::max(mx.first, e.u), std::max(mx.second, e.v)};
    }
    for (size_t b = 0; b < bands_.size(); ++b) {
      Band& band = bands_[b];
      if (min_uv[b].first > max_uv[b].first) continue;  // empty band
      band.inv_cell = std::pow(kBandRatio, first_band_ + static_cast<int>(b));
      band.u0 = min_uv[b].first;
      band.v0 = min_uv[b].second;
      const double cols = std::floor((max_uv[b].first - band.u0) * band.inv_cell) + 1;
      const double rows = std::floor((max_uv[b].second - band.v0) * band.inv_cell) + 1;
      // A band's grid is at most (cloud width / voxel) x (cloud height / voxel) cells.
      if (cols * rows > kMaxCells) {
        throw Error("ICP: a cloud spans " + std::to_string(cols) + " x " + std::to_string(rows) +
                    " voxels across its view, more than the projective index holds (" +
                    std::to_string(kMaxCells) + " cells)");
      }
      band.cols = static_cast<int>(cols);
      band.rows = static_cast<int>(rows);
      band.start.assign(static_cast<size_t>(band.cols) * band.rows + 1, 0);
    }
    // Counting sort of the point ids by cell (ids ascending within a cell).
    std::vector<uint32_t> cell_of(points.size());
    for (size_t i = 0; i < points.size(); ++i) {
      const Entry& e = entries[i];
      if (e.band == kNone) continue;
      Band& band = bands_[e.band - lo];
      const int cx = std::min(band.cols - 1, static_cast<int>((e.u - band.u0) * band.inv_cell));
      const int cy = std::min(band.rows - 1, static_cast<int>((e.v - band.v0) * band.inv_cell));
      cell_of[i] = static_cast<uint32_t>(cy * band.cols + cx);
      ++band.start[cell_of[i] + 1];
    }
    for (Band& band : bands_) {
      for (size_t c = 1; c < band.start.size(); ++c) band.start[c] += band.start[c - 1];
      band.ids.resize(band.start.empty() ? 0 : band.start.back());
    }
    std::vector<std::vector<uint32_t>> fill(bands_.size());
    for (size_t b = 0; b < bands_.size(); ++b) {
      fill[b].assign(bands_[b].start.begin(),
                     bands_[b].start.empty() ? bands_[b].start.begin() : bands_[b].start.end() - 1);
    }
    for (size_t i = 0; i < points.size(); ++i) {
      if (entries[i].band == kNone) continue;
      const size_t b = entries[i].band - lo;
      bands_[b].ids[fill[b][cell_of[i]]++] = static_cast<uint32_t>(i);
    }
  }

  // Calls visit(id) for every indexed point in the (2w+1)² cells around the projection of `p`
  // (this cloud's camera frame) in each band overlapping the depths p.z ± dz.
  template <class Visit>
  void ForNeighbours(const Eigen::Vector3d& p, double dz, int w, Visit&& visit) const {
    if (bands_.empty() || !(p.z() > 0)) return;
    const double u = p.x() / p.z(), v = p.y() / p.z();
    const int last = first_band_ + static_cast<int>(bands_.size()) - 1;
    const int k0 = p.z() - dz > 0 ? std::max(first_band_, BandOf(p.z() - dz)) : first_band_;
    const int k1 = std::min(last, BandOf(p.z() + dz));
    for (int k = k0; k <= k1; ++k) {
      const Band& band = bands_[k - first_band_];
      if (band.ids.empty()) continue;
      const double fx = (u - band.u0) * band.inv_cell, fy = (v - band.v0) * band.inv_cell;
      if (!(fx > -w - 1 && fy > -w - 1 && fx < band.cols + w && fy < band.rows + w)) continue;
      const int cx = static_cast<int>(std::floor(fx)), cy = static_cast<int>(std::floor(fy));
      const int x0 = std::max(0, cx - w), x1 = std::min(band.cols - 1, cx + w);
      const int y0 = std::max(0, cy - w), y1 = std::min(band.rows - 1, cy + w);
      for (int y = y0; y <= y1; ++y) {
        const uint32_t* row = band.start.data() + static_cast<size_t>(y) * band.cols;
        for (uint32_t n = row[x0], end = row[x1 + 1]; n < end; ++n) visit(band.ids[n]);
      }
    }
  }

 private:
  static constexpr int kNone = std::numeric_limits<int>::min();
  static constexpr double kMaxCells = 1 << 24;
  struct Band {
    double u0 = 0, v0 = 0;  // normalised coordinates of the grid's corner
    double inv_cell = 1;    // cells per unit of normalised coordinates
    int cols = 0, rows = 0;
    std::vector<uint32_t>
        start;  // cols * rows + 1: the ids of cell c are ids[start[c], start[c+1])
    std::vector<uint32_t> ids;
  };

  bool Indexable(const Eigen::Vector3f& p) const {
    return p.allFinite() && p.z() > 0 && std::isnormal(p.z() / voxel_);
  }
  // floor(log_√2(z / voxel)) for z > 0: z / voxel = m 2^e with m in [0.5, 1).
  int BandOf(double z) const {
    int e = 0;
    const double m = std::frexp(z / voxel_, &e);
    return 2 * (e - 1) + (m >= 0.5 * M_SQRT2 ? 1 : 0);
  }

  double voxel_ = 0;
  int first_band_ = 0;
  std::vector<Band> bands_;
};

struct IcpCloud::Impl {
  std::vector<Eigen::Vector3f> points;       // voxel-subsampled
  std::vector<Eigen::Matrix3f> covariances;  // GICP's, one per point
  std::vector<Eigen::Vector3f> normals;      // for the point-to-plane information; NaN if none
  ProjectiveIndex index;                     // over `points`
};

namespace {

std::vector<Eigen::Vector3f> Subsample(const std::vector<Eigen::Vector3f>& points, double voxel_m) {
  Cloud::Ptr raw(new Cloud);
  raw->reserve(points.size());
  for (const auto& p : points) raw->push_back(Point(p.x(), p.y(), p.z()));
  Cloud out;
  pcl::VoxelGrid<Point> grid;
  grid.setInputCloud(raw);
  const float v = static_cast<float>(voxel_m);
  grid.setLeafSize(v, v, v);
  grid.filter(out);
  std::vector<Eigen::Vector3f> result;
  result.reserve(out.size());
  for (const auto& p : out.points) result.emplace_back(p.x, p.y, p.z);
  return result;
}

// The nearest point of `target` within max_sq (squared metres) to `p` (target frame), or -1.
int Nearest(const IcpCloud::Impl& target, const Eigen::Vector3f& q, double max_m, double max_sq) {
  int best = -1;
  double best_sq = max_sq;
  target.index.ForNeighbours(q.cast<double>(), max_m, 1, [&](uint32_t id) {
    const double d2 = (target.points[id] - q).squaredNorm();
    if (d2 < best_sq) {  // ids are visited in a fixed order: ties go to the first
      best_sq = d2;
      best = static_cast<int>(id);
    }
  });
  return best;
}

}  // namespace

IcpCloud::IcpCloud(const std::vector<Eigen::Vector3f>& points, const IcpOptions& options)
    : impl_(std::make_unique<Impl>()) {
  if (!(options.voxel_m > 0)) {
    throw Error("ICP: the voxel size must be positive (the projective index's cell follows it)");
  }
  Impl& m = *impl_;
  m.points = Subsample(points, options.voxel_m);
  if (m.points.size() < 50) return;  // too few points: RefineIcp refuses the pair
  m.index = ProjectiveIndex(m.points, options.voxel_m);
  // Covariances and normals from each point's neighbours in the index (no tree).
  const double radius = kCovarianceRadius * options.voxel_m;
  const double radius_sq = radius * radius;
  m.covariances.resize(m.points.size());
  m.normals.assign(m.points.size(), Eigen::Vector3f::Constant(NAN));
  std::vector<std::pair<float, uint32_t>> near;
  for (size_t i = 0; i < m.points.size(); ++i) {
    const Eigen::Vector3f& p = m.points[i];
    near.clear();
    m.index.ForNeighbours(p.cast<double>(), radius, 2, [&](uint32_t id) {
      const float d2 = (m.points[id] - p).squaredNorm();
      if (d2 <= radius_sq) near.emplace_back(d2, id);
    });
    if (near.size() > static_cast<size_t>(kCovarianceNeighbours)) {
      std::nth_element(near.begin(), near.begin() + kCovarianceNeighbours, near.end());
      near.resize(kCovarianceNeighbours);
    }
    if (near.size() < static_cast<size_t>(kCovarianceMinNeighbours)) {
      m.covariances[i].setIdentity();
      continue;
    }
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& [d2, id] : near) mean += m.points[id].cast<double>();
    mean /= static_cast<double>(near.size());
    // The six distinct sums of d dᵀ (the same products and additions as the full outer
    // product, without its temporaries).
    double xx = 0, xy = 0, xz = 0, yy = 0, yz = 0, zz = 0;
    for (const auto& [d2, id] : near) {
      const Eigen::Vector3d d = m.points[id].cast<double>() - mean;
      xx += d.x() * d.x();
      xy += d.x() * d.y();
      xz += d.x() * d.z();
      yy += d.y() * d.y();
      yz += d.y() * d.z();
      zz += d.z() * d.z();
    }
    Eigen::Matrix3d cov;
    cov << xx, xy, xz, xy, yy, yz, xz, yz, zz;
    cov /= static_cast<double>(near.size());
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
    eig.computeDirect(cov);
    const Eigen::Matrix3d u = eig.eigenvectors();  // eigenvalues ascending: column 0 the normal
    m.covariances[i] =
        (u * Eigen::Vector3d(kGicpEpsilon, 1, 1).asDiagonal() * u.transpose()).cast<float>();
    m.normals[i] = u.col(0).cast<float>();
  }
}

IcpCloud::~IcpCloud() = default;
IcpCloud::IcpCloud(IcpCloud&&) noexcept = default;
IcpCloud& IcpCloud::operator=(IcpCloud&&) noexcept = default;
size_t IcpCloud::size() const { return impl_->points.size(); }
size_t IcpCloud::planar_size() const {
  return std::count_if(impl_->normals.begin(), impl_->normals.end(),
                       [](const Eigen::Vector3f& n) { return n.allFinite(); });
}

IcpResult RefineIcp(const IcpCloud& a_cloud, const IcpCloud& b_cloud,
                    const Eigen::Isometry3d& a_from_b_guess, const IcpOptions& options) {
  IcpResult result;
  result.a_from_b = a_from_b_guess;
  const IcpCloud::Impl& a = *a_cloud.impl_;
  const IcpCloud::Impl& b = *b_cloud.impl_;
  if (a.points.size() < 50 || b.points.size() < 50) return result;
  if (options.source_stride < 1) throw Error("ICP: the source stride must be at least 1");
  const size_t stride = static_cast<size_t>(options.source_stride);
  const size_t sources = (b.points.size() + stride - 1) / stride;
  const double max_m = options.max_correspondence_m, max_sq = max_m * max_m;
  // Gauss-Newton on the GICP cost Σ eᵢᵀ (Cₐ + R C_b Rᵀ)⁻¹ eᵢ, eᵢ = aⱼ − T bᵢ, with the nearest
  // target point aⱼ re-found by projection every iteration; T ← exp(δ) T (left perturbation:
  // ∂(T b)/∂δ = [I, −[T b]×]).
  Eigen::Isometry3d t = a_from_b_guess;
  bool converged = false;
  double best_cost = HUGE_VAL;  // mean cost of `best`
  Eigen::Isometry3d best = t;
  // The target point of each source point at t (-1: none), and at `best`.
  std::vector<int> match(b.points.size()), best_match;
  using Matrix6d = Eigen::Matrix<double, 6, 6>;
  using Vector6d = Eigen::Matrix<double, 6, 1>;
  // Each pass evaluates the cost at t, then (unless converged) takes one Gauss-Newton step.
  for (int iteration = 0;; ++iteration) {
    Matrix6d h = Matrix6d::Zero();
    Vector6d g = Vector6d::Zero();
    double cost = 0;
    int n = 0;
    // Per point in float (the 3x3 inverse of a covariance sum conditioned ~1e3 keeps 4 digits),
    // sums in double.
    const Eigen::Matrix3f r = t.linear().cast<float>();
    const Eigen::Isometry3f tf = t.cast<float>();
    for (size_t i = 0; i < b.points.size(); i += stride) {
      const Eigen::Vector3f p = tf * b.points[i];
      const int j = match[i] = Nearest(a, p, max_m, max_sq);
      if (j < 0) continue;
      const Eigen::Matrix3f w = (a.covariances[j] + r * b.covariances[i] * r.transpose()).inverse();
      const Eigen::Vector3f e = a.points[j] - p;
      // J = ∂e/∂δ = [−I, P], P = [p]×: JᵀWJ = [[W, −WP], [−PᵀW, PᵀWP]], JᵀWe = [−We, PᵀWe].
      const Eigen::Matrix3f px = Skew(p);
      const Eigen::Matrix3f wp = w * px;
      const Eigen::Vector3f we = w * e;
      h.topLeftCorner<3, 3>() += w.cast<double>();
      h.topRightCorner<3, 3>() -= wp.cast<double>();
      h.bottomRightCorner<3, 3>() -= (px * wp).cast<double>();  // Pᵀ = −P
      g.head<3>() -= we.cast<double>();
      g.tail<3>() -= (px * we).cast<double>();
      cost += e.dot(we);
      ++n;
    }
    if (n < 50) return result;  // lost the overlap
    // Converged when an iteration lowers the mean cost by less than min_cost_decrease: beyond
    // that, re-association only slides the clouds along their weakly constrained directions
    // (the cabinet: along the floor and the cabinet's face, at a constant cost).
    // The transform of the lowest cost is kept.
    const double mean_cost = cost / n;
    if (mean_cost < best_cost) {
      const bool small = mean_cost > (1 - options.min_cost_decrease) * best_cost;
      best_cost = mean_cost;
      best = t;
      best_match.swap(match);
      match.resize(b.points.size());
      if (small) break;
    } else {
      break;
    }
    if (converged || iteration == options.max_iterations) break;
    result.iterations = iteration + 1;
    h.bottomLeftCorner<3, 3>() = h.topRightCorner<3, 3>().transpose();
    const Vector6d delta = h.ldlt().solve(-g);
    if (!delta.allFinite()) return result;
    Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
    const double angle = delta.tail<3>().norm();
    if (angle > 0) step.linear() = Eigen::AngleAxisd(angle, delta.tail<3>() / angle).matrix();
    step.translation() = delta.head<3>();
    const Eigen::Isometry3d next = step * t;
    // PCL's GICP test: no rotation element moved more than epsilon_rotation, no translation
    // element more than epsilon_translation_m.
    const Eigen::Matrix4d change = (next.matrix() - t.matrix()).cwiseAbs();
    converged = change.topLeftCorner<3, 3>().maxCoeff() < options.epsilon_rotation &&
                change.topRightCorner<3, 1>().maxCoeff() < options.epsilon_translation_m;
    t = next;
  }
  if (best_match.empty()) return result;  // no finite cost
  t = best;
  // Re-orthonormalise.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(t.linear(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  t.linear() = svd.matrixU() * svd.matrixV().transpose();
  // Point-to-plane residuals against the target's normals, with the correspondences the cost
  // at `best` was evaluated with.
  Matrix6d h = Matrix6d::Zero();
  double sum_sq = 0;
  int n = 0;
  for (size_t i = 0; i < b.points.size(); i += stride) {
    const Eigen::Vector3d pb = b.points[i].cast<double>();
    const Eigen::Vector3d pa = t * pb;
    const int j = best_match[i];
    if (j < 0 || !a.normals[j].allFinite()) continue;
    const Eigen::Vector3d normal = a.normals[j].cast<double>();
    const double res = normal.dot(pa - a.points[j].cast<double>());
    const Eigen::Vector3d nb = t.linear().transpose() * normal;
    Eigen::Matrix<double, 1, 6> j6;
    j6.leftCols<3>() = nb.transpose();
    j6.rightCols<3>() = (-nb.transpose() * Skew(pb));
    h += j6.transpose() * j6;
    sum_sq += res * res;
    ++n;
  }
  result.correspondences = n;
  result.overlap = static_cast<double>(n) / static_cast<double>(sources);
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
