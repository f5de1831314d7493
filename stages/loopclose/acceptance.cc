#include "stages/loopclose/acceptance.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <unordered_map>

#include "stages/loopclose/candidates.h"

namespace strata::loopclose {

posegraph::Edge LoopEdge(const Candidate& c) {
  posegraph::Edge e;
  e.from = c.anchor;
  e.to = c.query;
  e.kind = posegraph::EdgeKind::kLoop;
  e.switchable = true;
  e.measurement2 = c.measured;
  e.information2 = c.information;
  return e;
}

int AcceptLoops(const Keyframes& keyframes, const LaserOptions& o,
                std::vector<Candidate>* candidates_out, posegraph::Graph* graph) {
  std::vector<Candidate>& candidates = *candidates_out;
  const std::vector<const posegraph::Node*>& nodes = keyframes.nodes;
  const size_t n = nodes.size();
  int accepted = 0;
  // Acceptance: thresholds, then strong score or a consistent partner.
  std::unordered_map<int64_t, size_t> node_index;
  for (size_t k = 0; k < n; ++k) node_index[nodes[k]->id] = k;
  const bool reject_degenerate = o.degenerate == "reject";
  const bool weak_axis_only = o.degenerate == "weak-axis";
  // The window is a square: a correction beyond its inscribed disc (towards a corner) is beyond
  // the drift the radius models, and most often a look-alike place.
  auto correction_m = [](const Candidate& c) {
    return std::hypot(c.measured.x - c.initial.x, c.measured.y - c.initial.y);
  };
  auto passes = [&](const Candidate& c) {
    return c.found && c.score >= o.min_score && c.hit_ratio >= o.min_hit_ratio &&
           correction_m(c) <= c.radius_m && !(reject_degenerate && c.degenerate);
  };
  // Partners have both ends within consistency_nodes keyframes: the passing candidates sorted
  // by query index, each compared with those whose query lies within that many (not all pairs:
  // a 60-minute log has thousands of candidates).
  std::vector<size_t> passing;  // candidate indices
  std::vector<size_t> query_of(candidates.size()), anchor_of(candidates.size());
  for (size_t i = 0; i < candidates.size(); ++i) {
    const Candidate& c = candidates[i];
    if (!passes(c)) continue;
    query_of[i] = node_index[c.query];
    anchor_of[i] = node_index[c.anchor];
    passing.push_back(i);
  }
  std::stable_sort(passing.begin(), passing.end(),
                   [&](size_t a, size_t b) { return query_of[a] < query_of[b]; });
  const int64_t window = std::max(0, o.consistency_nodes);
  size_t lo = 0;
  for (size_t p1 = 0; p1 < passing.size(); ++p1) {
    Candidate& c1 = candidates[passing[p1]];
    const size_t q1 = query_of[passing[p1]], a1 = anchor_of[passing[p1]];
    while (static_cast<int64_t>(query_of[passing[lo]]) < static_cast<int64_t>(q1) - window) ++lo;
    for (size_t p2 = lo; p2 < passing.size(); ++p2) {
      if (static_cast<int64_t>(query_of[passing[p2]]) > static_cast<int64_t>(q1) + window) break;
      if (p2 == p1) continue;
      const Candidate& c2 = candidates[passing[p2]];
      // A partner is independent evidence only with another query scan and another submap: one
      // scan matched wrongly to two submaps of a repeated structure agrees with itself, and so do
      // neighbouring scans matched to the same wrong place of one submap.
      if (o.independent_partners && (c2.query == c1.query || c2.submap == c1.submap)) continue;
      // A degenerate loop's cycle is checked across its axis only: too weak to vouch for a
      // loop that claims the full pose (a parallel corridor would).
      if (weak_axis_only && c2.degenerate && !c1.degenerate) continue;
      const size_t q2 = query_of[passing[p2]], a2 = anchor_of[passing[p2]];
      if (std::abs(static_cast<int64_t>(a1) - static_cast<int64_t>(a2)) > o.consistency_nodes) {
        continue;
      }
      // anchor1 -> query1 (loop 1) -> query2 (front end) -> anchor2 (loop 2 reversed) ->
      // anchor1 (front end) should be the identity.
      const Pose2 cycle = c1.measured * Between(nodes[q1]->pose2, nodes[q2]->pose2) *
                          c2.measured.Inverse() * Between(nodes[a2]->pose2, nodes[a1]->pose2);
      // A degenerate loop says nothing along its weak axis: that part of the cycle (anchor 1's
      // frame) is not checked. Two different weak axes leave nothing translational to check.
      Eigen::Vector2d gap(cycle.x, cycle.y);
      if (weak_axis_only) {
        if (c1.degenerate) gap -= gap.dot(c1.weak_axis) * c1.weak_axis;
        if (c2.degenerate) {
          const Eigen::Vector2d w2 =
              Eigen::Rotation2Dd(NormalizeAngle(nodes[a2]->pose2.yaw - nodes[a1]->pose2.yaw)) *
              c2.weak_axis;
          gap -= gap.dot(w2) * w2;
        }
      }
      if (gap.norm() <= o.consistency_m && std::abs(cycle.yaw) <= o.consistency_rad) {
        ++c1.consistent_partners;
      }
    }
  }
  for (Candidate& c : candidates) {
    if (!c.found) continue;
    if (c.score < o.min_score) {
      c.reason = "rejected: refined score " + Fixed(c.score) + " < " + Fixed(o.min_score, 2);
    } else if (c.hit_ratio < o.min_hit_ratio) {
      c.reason = "rejected: hit ratio " + Fixed(c.hit_ratio) + " < " + Fixed(o.min_hit_ratio, 2);
    } else if (correction_m(c) > c.radius_m) {
      c.reason = "rejected: correction " + Fixed(correction_m(c)) + " m beyond the search radius " +
                 Fixed(c.radius_m) + " m";
    } else if (c.degenerate && reject_degenerate) {
      c.reason = "rejected: degenerate fit (corridor), ambiguous along its axis";
    } else if (c.degenerate && weak_axis_only &&
               c.consistent_partners < o.degenerate_min_partners) {
      c.reason = "rejected: degenerate fit (corridor) with " +
                 std::to_string(c.consistent_partners) + " consistent partner(s), fewer than " +
                 std::to_string(o.degenerate_min_partners) + " (score " + Fixed(c.score) + ")";
    } else if (c.consistent_partners > 0) {
      c.accepted = true;
      c.reason = "accepted: score " + Fixed(c.score) + ", hit ratio " + Fixed(c.hit_ratio) +
                 ", consistent with " + std::to_string(c.consistent_partners) + " other loop(s)";
    } else if (c.score >= o.strong_score &&
               (o.strong_max_radius_m <= 0 || c.radius_m <= o.strong_max_radius_m)) {
      c.accepted = true;
      c.reason = "accepted: strong score " + Fixed(c.score) + " >= " + Fixed(o.strong_score, 2) +
                 " (no consistent partner)";
    } else if (c.score >= o.strong_score) {
      c.reason = "rejected: strong score " + Fixed(c.score) + " from a search radius of " +
                 Fixed(c.radius_m, 2) + " m > " + Fixed(o.strong_max_radius_m, 2) +
                 " m and no consistent partner";
    } else {
      c.reason = "rejected: score " + Fixed(c.score) + " < strong " + Fixed(o.strong_score, 2) +
                 " and no consistent partner";
    }
    if (c.accepted && c.degenerate && weak_axis_only) {
      c.reason += "; degenerate (corridor): no information along its axis";
    }
    if (!c.accepted) continue;
    graph->edges.push_back(LoopEdge(c));
    ++accepted;
  }
  return accepted;
}

}  // namespace strata::loopclose
