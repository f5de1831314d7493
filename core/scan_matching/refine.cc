#include "core/scan_matching/refine.h"

#include <ceres/ceres.h>
#include <ceres/cubic_interpolation.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Eigenvalues>

namespace strata::scan_matching {

namespace {

// The field as a ceres grid: row = y cell, column = x cell; 0 outside.
struct FieldGrid {
  enum { DATA_DIMENSION = 1 };
  explicit FieldGrid(const LikelihoodField& f) : field(f) {}
  void GetValue(int row, int col, double* value) const { *value = field.at(col, row); }
  const LikelihoodField& field;
};

// r_i = sqrt(1 - F(R(yaw) p_i + t)), F the bicubic interpolation of the field at cell coordinates
// ((x - origin_x) / res - 1/2, (y - origin_y) / res - 1/2).
// With a pool, the points are shared among its threads: each residual (and its derivatives) is
// computed alone and written to its own slot, so the values do not depend on the threads.
struct FieldCost {
  FieldCost(const ceres::BiCubicInterpolator<FieldGrid>& interpolator, const Points& points,
            const LikelihoodField& field, WorkerPool* pool)
      : interpolator(interpolator), points(points), field(field), pool(pool) {}
  template <typename T>
  bool operator()(const T* const pose, T* residuals) const {
    const T c = ceres::cos(pose[2]);
    const T s = ceres::sin(pose[2]);
    const int n = static_cast<int>(points.size());
    if (pool != nullptr && pool->threads() > 1) {
      pool->For(n, [&](int, int begin, int end) { Residuals(pose, c, s, begin, end, residuals); });
    } else {
      Residuals(pose, c, s, 0, n, residuals);
    }
    return true;
  }
  template <typename T>
  void Residuals(const T* const pose, const T& c, const T& s, int begin, int end,
                 T* residuals) const {
    const double inv_res = 1.0 / field.resolution_m();
    for (int i = begin; i < end; ++i) {
      const T x = c * points[i].x() - s * points[i].y() + pose[0];
      const T y = s * points[i].x() + c * points[i].y() + pose[1];
      const T col = (x - field.origin_m().x()) * inv_res - 0.5;
      const T row = (y - field.origin_m().y()) * inv_res - 0.5;
      T value;
      interpolator.Evaluate(row, col, &value);
      // sqrt(1 - F) ~ d / (sqrt(2) sigma) near a surface (a point-to-line residual, quadratic
      // cost) and saturates at 1 far from any (robust). The epsilon keeps the root smooth.
      T u = 1.0 - value;
      if (u < T(0.0)) u = T(0.0);
      residuals[i] = ceres::sqrt(u + 1e-4);
    }
  }
  const ceres::BiCubicInterpolator<FieldGrid>& interpolator;
  const Points& points;
  const LikelihoodField& field;
  WorkerPool* pool;
};

struct PriorCost {
  PriorCost(const Pose2& prior, double wt, double wr) : prior(prior), wt(wt), wr(wr) {}
  template <typename T>
  bool operator()(const T* const pose, T* r) const {
    r[0] = wt * (pose[0] - prior.x);
    r[1] = wt * (pose[1] - prior.y);
    // Angle difference wrapped to (-pi, pi] for values near the prior.
    T d = pose[2] - prior.yaw;
    const double two_pi = 2.0 * 3.14159265358979323846;
    while (d > T(3.14159265358979323846)) d -= two_pi;
    while (d < T(-3.14159265358979323846)) d += two_pi;
    r[2] = wr * d;
    return true;
  }
  Pose2 prior;
  double wt, wr;
};

double BicubicScore(const ceres::BiCubicInterpolator<FieldGrid>& interpolator,
                    const LikelihoodField& field, const Points& points, const double* pose) {
  const double c = std::cos(pose[2]), s = std::sin(pose[2]);
  const double inv_res = 1.0 / field.resolution_m();
  double sum = 0.0;
  for (const auto& p : points) {
    const double x = c * p.x() - s * p.y() + pose[0];
    const double y = s * p.x() + c * p.y() + pose[1];
    double v = 0.0;
    interpolator.Evaluate((y - field.origin_m().y()) * inv_res - 0.5,
                          (x - field.origin_m().x()) * inv_res - 0.5, &v);
    sum += v;
  }
  return sum;
}

}  // namespace

namespace {

// The curvature by central differences of the bicubic score (ScoreHessian): the 19 score
// evaluations (the centre, ±h on each axis, the four corners of each pair of axes) are shared
// among the pool's threads, each written to its own slot, then combined in one fixed order.
// `centre_sum`, when given, receives the summed score at `pose` (the centre evaluation).
Eigen::Matrix3d ScoreHessian(const ceres::BiCubicInterpolator<FieldGrid>& interpolator,
                             const LikelihoodField& field, const Points& points, const Pose2& pose,
                             WorkerPool* pool, double* centre_sum) {
  double mean_range = 0.0;
  for (const auto& p : points) mean_range += p.norm();
  mean_range = std::max(1.0, mean_range / points.size());
  const double ht = 0.4 * field.resolution_m();
  const double step[3] = {ht, ht, ht / mean_range};
  const double x0[3] = {pose.x, pose.y, pose.yaw};
  // Evaluation k moves axis i by di, then axis j by dj.
  struct Offset {
    int i;
    double di;
    int j;
    double dj;
  };
  std::vector<Offset> offsets;
  offsets.reserve(19);
  offsets.push_back({0, 0.0, 0, 0.0});  // the centre (unmoved)
  for (int i = 0; i < 3; ++i) {
    offsets.push_back({i, step[i], i, 0.0});
    offsets.push_back({i, -step[i], i, 0.0});
    for (int j = i + 1; j < 3; ++j) {
      offsets.push_back({i, step[i], j, step[j]});
      offsets.push_back({i, step[i], j, -step[j]});
      offsets.push_back({i, -step[i], j, step[j]});
      offsets.push_back({i, -step[i], j, -step[j]});
    }
  }
  std::vector<double> f(offsets.size());
  auto evaluate = [&](int, int begin, int end) {
    for (int k = begin; k < end; ++k) {
      double x[3] = {x0[0], x0[1], x0[2]};
      if (k > 0) {
        x[offsets[k].i] += offsets[k].di;
        x[offsets[k].j] += offsets[k].dj;
      }
      f[k] = BicubicScore(interpolator, field, points, x);
    }
  };
  if (pool != nullptr) {
    pool->For(static_cast<int>(offsets.size()), evaluate);
  } else {
    evaluate(0, 0, static_cast<int>(offsets.size()));
  }
  const double f0 = f[0];
  if (centre_sum != nullptr) *centre_sum = f0;
  Eigen::Matrix3d h;
  int k = 1;
  for (int i = 0; i < 3; ++i) {
    h(i, i) = (f[k] - 2 * f0 + f[k + 1]) / (step[i] * step[i]);
    k += 2;
    for (int j = i + 1; j < 3; ++j) {
      h(i, j) = h(j, i) = (f[k] - f[k + 1] - f[k + 2] + f[k + 3]) / (4 * step[i] * step[j]);
      k += 4;
    }
  }
  // Information = minus the curvature of the summed score, projected onto the PSD cone.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(-h);
  const Eigen::Vector3d ev = es.eigenvalues().cwiseMax(0.0);
  return es.eigenvectors() * ev.asDiagonal() * es.eigenvectors().transpose();
}

}  // namespace

RefineResult Refine(const LikelihoodField& field, const Points& points, const Pose2& initial,
                    const Pose2& prior, const RefineOptions& options) {
  return Refine(field, points, initial, prior, options, nullptr);
}

RefineResult Refine(const LikelihoodField& field, const Points& points, const Pose2& initial,
                    const Pose2& prior, const RefineOptions& options, WorkerPool* pool) {
  RefineResult result;
  result.pose = initial;
  result.point_count = static_cast<int>(points.size());
  if (points.size() < 4) return result;
  const FieldGrid grid(field);
  const ceres::BiCubicInterpolator<FieldGrid> interpolator(grid);
  double pose[3] = {initial.x, initial.y, initial.yaw};
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  auto* field_cost = new ceres::AutoDiffCostFunction<FieldCost, ceres::DYNAMIC, 3>(
      new FieldCost(interpolator, points, field, pool), static_cast<int>(points.size()));
  problem.AddResidualBlock(field_cost, nullptr, pose);
  if (options.translation_weight > 0 || options.rotation_weight > 0) {
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PriorCost, 3, 3>(new PriorCost(
                                 prior, options.translation_weight, options.rotation_weight)),
                             nullptr, pose);
  }
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.num_threads = 1;
  solver_options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  result.pose = {pose[0], pose[1], NormalizeAngle(pose[2])};
  // The score is the curvature's centre evaluation (the same pose and points).
  double sum = 0.0;
  result.hessian = ScoreHessian(interpolator, field, points, result.pose, pool, &sum);
  result.score = sum / points.size();
  return result;
}

Eigen::Matrix3d ScoreHessian(const LikelihoodField& field, const Points& points,
                             const Pose2& pose) {
  if (points.empty()) return Eigen::Matrix3d::Zero();
  const FieldGrid grid(field);
  const ceres::BiCubicInterpolator<FieldGrid> interpolator(grid);
  return ScoreHessian(interpolator, field, points, pose, nullptr, nullptr);
}

Eigen::Matrix3d MatchInformation(const RefineResult& result, double scale) {
  Eigen::Matrix3d info = result.hessian * scale;
  info = 0.5 * (info + info.transpose()).eval();
  // Keep it positive definite for the graph: a small ridge relative to its size.
  const double ridge = 1e-6 * std::max(1.0, info.trace());
  info += ridge * Eigen::Matrix3d::Identity();
  return info;
}

Degeneracy DetectDegeneracy(const Eigen::Matrix3d& hessian, double min_ratio) {
  Degeneracy d;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(hessian.topLeftCorner<2, 2>());
  const double lo = std::max(0.0, es.eigenvalues()[0]);
  const double hi = es.eigenvalues()[1];
  d.ratio = hi > 0 ? lo / hi : 0.0;
  d.weak_axis = es.eigenvectors().col(0).normalized();
  if (d.weak_axis.x() < 0 || (d.weak_axis.x() == 0 && d.weak_axis.y() < 0))
    d.weak_axis = -d.weak_axis;
  d.degenerate = d.ratio < min_ratio;
  return d;
}

Eigen::Matrix3d WithoutWeakAxis(const Eigen::Matrix3d& info, const Eigen::Vector2d& weak) {
  Eigen::Matrix3d a = Eigen::Matrix3d::Identity();
  a.topLeftCorner<2, 2>() -= weak * weak.transpose();
  const Eigen::Matrix3d out = a.transpose() * info * a;
  return out + 1e-6 * std::max(1.0, out.trace()) * Eigen::Matrix3d::Identity();
}

Eigen::Matrix3d InformationInFrame(const Eigen::Matrix3d& map_information, double yaw_rad) {
  // delta_map = A delta_local with A = blockdiag(R(yaw), 1): Omega_local = A^T Omega_map A.
  Eigen::Matrix3d a = Eigen::Matrix3d::Identity();
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  a(0, 0) = c;
  a(0, 1) = -s;
  a(1, 0) = s;
  a(1, 1) = c;
  return a.transpose() * map_information * a;
}

}  // namespace strata::scan_matching
