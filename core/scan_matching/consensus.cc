#include "core/scan_matching/consensus.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>

namespace strata::scan_matching {

bool Agrees(const Pose2& map_from_session, const PlacementHypothesis& h, double travel_m,
            const ConsensusOptions& o) {
  const Pose2 placed = map_from_session * h.session_from_anchor;
  const double tolerance_m =
      std::min(o.tolerance_m + o.tolerance_per_m * travel_m, o.max_tolerance_m);
  const double tolerance_rad =
      std::min(o.tolerance_rad + o.tolerance_rad_per_m * travel_m, o.max_tolerance_rad);
  return (placed.translation() - h.map_from_anchor.translation()).norm() <= tolerance_m &&
         std::abs(NormalizeAngle(placed.yaw - h.map_from_anchor.yaw)) <= tolerance_rad;
}

double TravelFrom(const std::vector<PlacementHypothesis>& hypotheses, const std::vector<int>& set,
                  const PlacementHypothesis& h) {
  double best = std::numeric_limits<double>::infinity();
  for (int k : set) best = std::min(best, std::abs(hypotheses[k].travel_m - h.travel_m));
  return set.empty() ? 0.0 : best;
}

TransformFit FitTransform(const std::vector<PlacementHypothesis>& hypotheses,
                          const std::vector<int>& chosen, const Pose2& initial) {
  TransformFit fit;
  fit.map_from_session = initial;
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
  // The residuals are nearly linear in (x, y) and smooth in yaw: a few Gauss-Newton steps
  // converge from any member's own transform (they agree within the tolerances).
  for (int iteration = 0; iteration < 20; ++iteration) {
    normal.setZero();
    Eigen::Vector3d gradient = Eigen::Vector3d::Zero();
    const Pose2& x = fit.map_from_session;
    for (int k : chosen) {
      const PlacementHypothesis& h = hypotheses[k];
      const Pose2 placed = x * h.session_from_anchor;
      const Eigen::Vector3d r(placed.x - h.map_from_anchor.x, placed.y - h.map_from_anchor.y,
                              NormalizeAngle(placed.yaw - h.map_from_anchor.yaw));
      Eigen::Matrix3d j = Eigen::Matrix3d::Identity();
      j(0, 2) = -(placed.y - x.y);  // d(R(yaw) a + t)/dyaw = R'(yaw) a
      j(1, 2) = placed.x - x.x;
      normal += j.transpose() * h.information * j;
      gradient += j.transpose() * h.information * r;
    }
    const Eigen::Vector3d step = -normal.ldlt().solve(gradient);
    if (!step.allFinite()) break;
    fit.map_from_session = {x.x + step.x(), x.y + step.y(), NormalizeAngle(x.yaw + step.z())};
    if (step.head<2>().norm() < 1e-9 && std::abs(step.z()) < 1e-10) break;
  }
  fit.covariance = normal.ldlt().solve(Eigen::Matrix3d::Identity());
  fit.covariance = 0.5 * (fit.covariance + fit.covariance.transpose()).eval();
  return fit;
}

namespace {

// The hypotheses `map_from_session` places within the tolerances, the trajectory length counted
// from hypothesis `from`'s anchor, or (from < 0) from the nearest of `known`.
std::vector<int> SupportOf(const std::vector<PlacementHypothesis>& hypotheses,
                           const Pose2& map_from_session, int from, const std::vector<int>& known,
                           const ConsensusOptions& o) {
  std::vector<int> support;
  for (int j = 0; j < static_cast<int>(hypotheses.size()); ++j) {
    const double travel = from >= 0 ? std::abs(hypotheses[j].travel_m - hypotheses[from].travel_m)
                                    : TravelFrom(hypotheses, known, hypotheses[j]);
    if (Agrees(map_from_session, hypotheses[j], travel, o)) support.push_back(j);
  }
  return support;
}

double ScoreOf(const std::vector<PlacementHypothesis>& hypotheses, const std::vector<int>& set) {
  double sum = 0.0;
  for (int k : set) sum += hypotheses[k].score;
  return sum;
}

// Strictly better support: more members, then a higher summed score (earlier index on ties, as
// candidates are visited in index order and only a strictly better one replaces the best).
bool BetterSupport(const std::vector<PlacementHypothesis>& hypotheses, const std::vector<int>& a,
                   const std::vector<int>& b) {
  if (a.size() != b.size()) return a.size() > b.size();
  return ScoreOf(hypotheses, a) > ScoreOf(hypotheses, b);
}

}  // namespace

Consensus FindConsensus(const std::vector<PlacementHypothesis>& hypotheses,
                        const ConsensusOptions& o) {
  Consensus result;
  const int n = static_cast<int>(hypotheses.size());
  std::vector<std::vector<int>> supports(n);
  int best = -1;
  for (int i = 0; i < n; ++i) {
    supports[i] = SupportOf(hypotheses, hypotheses[i].MapFromSession(), i, {}, o);
    if (best < 0 || BetterSupport(hypotheses, supports[i], supports[best])) best = i;
  }
  if (best < 0) return result;
  result.support = supports[best];
  result.fit = FitTransform(hypotheses, result.support, hypotheses[best].MapFromSession());
  std::vector<int> refined =
      SupportOf(hypotheses, result.fit.map_from_session, -1, result.support, o);
  // The fit may take in more (never fewer: a fit between the members may leave an end one out).
  if (refined.size() > result.support.size()) {
    result.support = std::move(refined);
    result.fit = FitTransform(hypotheses, result.support, result.fit.map_from_session);
  }
  // The rival: the best support sharing no member with the chosen one.
  for (int i = 0; i < n; ++i) {
    bool disjoint = true;
    for (int k : supports[i]) {
      for (int m : result.support) disjoint = disjoint && k != m;
    }
    if (disjoint && !supports[i].empty() &&
        (result.rival.empty() || BetterSupport(hypotheses, supports[i], result.rival))) {
      result.rival = supports[i];
    }
  }
  return result;
}

}  // namespace strata::scan_matching
