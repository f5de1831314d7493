#include "stages/loopclose/revisits.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <unordered_map>

#include "core/truth/truth.h"
#include "stages/loopclose/candidates.h"

namespace strata::loopclose {

namespace {

// Why no accepted loop covers the revisit of keyframe k to keyframe j (indices): the candidates
// of the queries near k against submaps near j, or, without one, why the nearest query did not
// search j's submap.
std::string WhyMissed(const Keyframes& kf, const std::vector<Submap>& submaps,
                      const std::vector<Candidate>& candidates,
                      const std::unordered_map<int64_t, size_t>& index_of, size_t k, size_t j,
                      const LaserOptions& o) {
  const Candidate* best = nullptr;
  size_t near_queries = 0;
  for (const Candidate& c : candidates) {
    const size_t q = index_of.at(c.query);
    if (q + kRevisitNearKeyframes < k || q > k + kRevisitNearKeyframes) continue;
    ++near_queries;
    const size_t first = index_of.at(c.first), last = index_of.at(c.last);
    if (j + kRevisitNearKeyframes < first || j > last + kRevisitNearKeyframes) continue;
    if (best == nullptr || (c.found && (!best->found || c.score > best->score))) best = &c;
  }
  if (best != nullptr) {
    return "candidate query " + std::to_string(best->query) + " -> anchor " +
           std::to_string(best->anchor) + " " + best->reason;
  }
  // The submap holding j, seen from the query keyframe nearest k.
  const size_t stride = static_cast<size_t>(std::max(1, o.query_stride));
  const size_t q = std::min(kf.nodes.size() - 1, (k + stride / 2) / stride * stride);
  int m = -1;
  for (size_t i = 0; i < submaps.size() && m < 0; ++i) {
    if (std::find(submaps[i].nodes.begin(), submaps[i].nodes.end(), j) != submaps[i].nodes.end()) {
      m = static_cast<int>(i);
    }
  }
  if (m < 0) return "no submap holds the earlier keyframe";
  const Submap& sm = submaps[m];
  if (sm.s_last > kf.s[q] - o.min_travel_m) {
    return "no candidate: the earlier submap ends less than " + Fixed(o.min_travel_m, 1) +
           " m of estimated travel before query " + std::to_string(kf.nodes[q]->id);
  }
  const double travel = kf.s[q] - sm.s_anchor;
  const double radius = std::min(o.max_radius_m, o.base_radius_m + o.radius_per_m * travel);
  const double distance = (kf.nodes[q]->pose2.translation() - sm.center).norm();
  if (distance > radius + sm.extent_m) {
    return "no candidate: the estimate puts query " + std::to_string(kf.nodes[q]->id) + " " +
           Fixed(distance) + " m from submap " + std::to_string(m) + "'s centre, beyond its " +
           "search radius " + Fixed(radius) + " m + extent " + Fixed(sm.extent_m) + " m";
  }
  return "no candidate: submap " + std::to_string(m) + " is within the search radius of query " +
         std::to_string(kf.nodes[q]->id) + " but not among its " +
         std::to_string(o.max_candidates_per_query) + " best ranked (or its visit's " +
         std::to_string(o.submaps_per_visit) + ", 0: all) (" + std::to_string(near_queries) +
         " candidates of nearby queries)";
}

}  // namespace

RevisitAudit AuditRevisits(const Keyframes& kf, const std::vector<Submap>& submaps,
                           const std::vector<Candidate>& candidates,
                           const trajectory::Trajectory& truth_trajectory, const LaserOptions& o) {
  RevisitAudit a;
  const size_t n = kf.nodes.size();
  std::unordered_map<int64_t, size_t> index_of;
  for (size_t k = 0; k < n; ++k) index_of[kf.nodes[k]->id] = k;
  // The true pose of every keyframe that has one; revisits among those, in keyframe order.
  std::vector<std::optional<Pose2>> truth(n);
  std::vector<Pose2> poses;
  std::vector<size_t> keyframe_of;
  for (size_t k = 0; k < n; ++k) {
    if (!kf.nodes[k]->stamp) continue;
    const auto p = truth::PoseAt(truth_trajectory, *kf.nodes[k]->stamp);
    if (!p) continue;
    truth[k] = truth::PlanarPose(*p);
    poses.push_back(*truth[k]);
    keyframe_of.push_back(k);
  }
  // Accepted loops against the truth.
  std::vector<const Candidate*> accepted;
  for (const Candidate& c : candidates) {
    if (!c.accepted) continue;
    const size_t q = index_of.at(c.query), an = index_of.at(c.anchor);
    if (!truth[q] || !truth[an]) continue;
    ++a.accepted;
    const Pose2 true_rel = Between(*truth[an], *truth[q]);
    const Pose2 e = Between(true_rel, c.measured);  // in the query's (measured) frame
    Eigen::Vector2d gap = c.measured.translation() - true_rel.translation();  // anchor frame
    if (c.degenerate && o.degenerate == "weak-axis") gap -= gap.dot(c.weak_axis) * c.weak_axis;
    const LoopError err{c.query, c.anchor, gap.norm(), std::abs(e.yaw)};
    if (err.error_m > kFalseLoopM || err.error_rad > kFalseLoopRad) {
      a.false_loops.push_back(err);
    } else {
      a.max_error_m = std::max(a.max_error_m, err.error_m);
      a.max_error_rad = std::max(a.max_error_rad, err.error_rad);
      accepted.push_back(&c);
    }
  }
  for (const truth::Revisit& r : truth::FindRevisits(poses, {})) {
    const size_t k = keyframe_of[r.pose], j = keyframe_of[r.earlier];
    ++a.revisits;
    bool covered = false;
    for (const Candidate* c : accepted) {
      const size_t q = index_of.at(c->query);
      if (q + kRevisitNearKeyframes < k || q > k + kRevisitNearKeyframes) continue;
      const size_t first = index_of.at(c->first), last = index_of.at(c->last);
      if (j + kRevisitNearKeyframes < first || j > last + kRevisitNearKeyframes) continue;
      covered = true;
      break;
    }
    if (covered) {
      ++a.covered;
      continue;
    }
    a.missed.push_back({kf.nodes[k]->id, kf.nodes[j]->id, r.distance_m, r.yaw_rad,
                        WhyMissed(kf, submaps, candidates, index_of, k, j, o)});
  }
  a.recall = a.revisits > 0 ? static_cast<double>(a.covered) / a.revisits : 1.0;
  return a;
}

Json ToJson(const RevisitAudit& a) {
  Json missed = Json::array();
  for (const MissedRevisit& m : a.missed) {
    missed.push_back({{"query", m.query},
                      {"earlier", m.earlier},
                      {"true_distance_m", m.distance_m},
                      {"true_yaw_rad", m.yaw_rad},
                      {"why", m.why}});
  }
  Json false_loops = Json::array();
  for (const LoopError& e : a.false_loops) {
    false_loops.push_back({{"query", e.query},
                           {"anchor", e.anchor},
                           {"error_m", e.error_m},
                           {"error_rad", e.error_rad}});
  }
  return Json{{"definition",
               "a keyframe within 1 m and 30 deg of an earlier one (ground truth), more than 10 m "
               "of travel back; covered by an accepted loop whose query is within " +
                   std::to_string(kRevisitNearKeyframes) +
                   " keyframes of it and whose submap reaches within as many of the earlier one"},
              {"revisits", a.revisits},
              {"covered", a.covered},
              {"recall", a.recall},
              {"accepted_checked", a.accepted},
              {"false_loops", a.false_loops.size()},
              {"false_loop_limits", {{"m", kFalseLoopM}, {"rad", kFalseLoopRad}}},
              {"max_true_loop_error_m", a.max_error_m},
              {"max_true_loop_error_rad", a.max_error_rad},
              {"false", std::move(false_loops)},
              {"missed", std::move(missed)}};
}

}  // namespace strata::loopclose
