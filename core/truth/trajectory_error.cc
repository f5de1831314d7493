#include "core/truth/trajectory_error.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "common/error.h"

namespace strata::truth {
using trajectory::Trajectory;

double RotationAngleDeg(const Eigen::Matrix3d& r) {
  const double c = std::clamp((r.trace() - 1.0) / 2.0, -1.0, 1.0);
  // acos loses precision near 0; use atan2 of the skew part's norm.
  const Eigen::Vector3d w(r(2, 1) - r(1, 2), r(0, 2) - r(2, 0), r(1, 0) - r(0, 1));
  return std::atan2(0.5 * w.norm(), c) * 180.0 / std::numbers::pi;
}

std::vector<std::pair<size_t, size_t>> Associate(const Trajectory& estimate,
                                                 const Trajectory& reference, double max_dt) {
  // Candidates: for each estimate pose, the reference poses within max_dt (both sides of the
  // nearest one), then a greedy one-to-one choice by |dt| (ties by index, so deterministic).
  struct Candidate {
    double dt;
    size_t e, r;
  };
  std::vector<size_t> order(reference.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return reference[a].stamp < reference[b].stamp; });
  std::vector<Candidate> candidates;
  for (size_t e = 0; e < estimate.size(); ++e) {
    const double s = estimate[e].stamp;
    auto it = std::lower_bound(order.begin(), order.end(), s - max_dt,
                               [&](size_t r, double v) { return reference[r].stamp < v; });
    for (; it != order.end() && reference[*it].stamp <= s + max_dt; ++it) {
      candidates.push_back({std::abs(reference[*it].stamp - s), e, *it});
    }
  }
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
    if (a.dt != b.dt) return a.dt < b.dt;
    if (a.e != b.e) return a.e < b.e;
    return a.r < b.r;
  });
  std::vector<bool> used_e(estimate.size(), false), used_r(reference.size(), false);
  std::vector<std::pair<size_t, size_t>> pairs;
  for (const Candidate& c : candidates) {
    if (used_e[c.e] || used_r[c.r]) continue;
    used_e[c.e] = used_r[c.r] = true;
    pairs.emplace_back(c.e, c.r);
  }
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

ErrorStats Stats(std::vector<double> v) {
  ErrorStats s;
  s.count = v.size();
  if (v.empty()) return s;
  double sum = 0, sum2 = 0;
  for (double x : v) {
    sum += x;
    sum2 += x * x;
  }
  s.mean = sum / v.size();
  s.rmse = std::sqrt(sum2 / v.size());
  double var = 0;
  for (double x : v) var += (x - s.mean) * (x - s.mean);
  s.std = v.size() > 1 ? std::sqrt(var / (v.size() - 1)) : 0.0;
  std::sort(v.begin(), v.end());
  s.min = v.front();
  s.max = v.back();
  s.median = v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  return s;
}

AteResult ComputeAte(const Trajectory& estimate, const Trajectory& reference,
                     const AteOptions& options) {
  AteResult result;
  result.estimate_poses = estimate.size();
  result.reference_poses = reference.size();
  const auto pairs = Associate(estimate, reference, options.max_dt);
  if (pairs.size() < 3) {
    throw Error("ATE: only " + std::to_string(pairs.size()) + " poses match within " +
                std::to_string(options.max_dt) + " s (need 3)");
  }
  Eigen::Matrix3Xd src(3, pairs.size()), dst(3, pairs.size());
  for (size_t k = 0; k < pairs.size(); ++k) {
    src.col(k) = estimate[pairs[k].first].pose.translation();
    dst.col(k) = reference[pairs[k].second].pose.translation();
  }
  const Eigen::Matrix4d t = Eigen::umeyama(src, dst, options.sim3);
  const Eigen::Matrix3d sr = t.topLeftCorner<3, 3>();
  result.scale = options.sim3 ? std::cbrt(sr.determinant()) : 1.0;
  result.reference_from_estimate.linear() = sr / result.scale;
  result.reference_from_estimate.translation() = t.topRightCorner<3, 1>();
  std::vector<double> errors(pairs.size());
  for (size_t k = 0; k < pairs.size(); ++k)
    errors[k] = (sr * src.col(k) + t.topRightCorner<3, 1>() - dst.col(k)).norm();
  result.translation_m = Stats(std::move(errors));
  return result;
}

RpeResult ComputeRpe(const Trajectory& estimate, const Trajectory& reference,
                     const RpeOptions& options) {
  const auto pairs = Associate(estimate, reference, options.max_dt);
  std::vector<double> trans, rot;
  for (size_t a = 0; a < pairs.size(); ++a) {
    const double target = estimate[pairs[a].first].stamp + options.delta_s;
    size_t b = a + 1;
    while (b < pairs.size() && estimate[pairs[b].first].stamp < target) ++b;
    if (b >= pairs.size()) break;
    const Eigen::Isometry3d p =
        estimate[pairs[a].first].pose.inverse() * estimate[pairs[b].first].pose;
    const Eigen::Isometry3d q =
        reference[pairs[a].second].pose.inverse() * reference[pairs[b].second].pose;
    const Eigen::Isometry3d e = q.inverse() * p;
    trans.push_back(e.translation().norm());
    rot.push_back(RotationAngleDeg(e.linear()));
  }
  if (trans.empty())
    throw Error("RPE: no pose pairs " + std::to_string(options.delta_s) + " s apart match");
  return {Stats(std::move(trans)), Stats(std::move(rot))};
}

}  // namespace strata::truth
