#include "stages/align/search.h"

#include <cstdio>
#include <string>

#include "core/scan_matching/global_search.h"
#include "core/scan_matching/refine.h"

namespace strata::align {
namespace sm = scan_matching;

std::string Fixed(double v, int digits) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.*f", digits, v);
  return buffer;
}

void MatchSubmap(const MapStacks& map, const Submap& submap, const Options& o,
                 const Pose2* predicted, Candidate* candidate) {
  Candidate& c = *candidate;
  if (static_cast<int>(submap.refine_points.size()) < o.min_points) {
    c.reason = "rejected: " + std::to_string(submap.refine_points.size()) +
               " points in the submap, fewer than " + std::to_string(o.min_points);
    return;
  }
  sm::BranchAndBoundStats stats;
  sm::MatchResult coarse;
  if (predicted == nullptr) {
    coarse =
        sm::GlobalMatch(*map.coarse, submap.global_points, o.min_score, o.angular_step_rad, &stats);
    c.scored = stats.scored_candidates;
    if (coarse.found) {
      // Two coarse cells and two coarse heading steps around it, on the fine field.
      const double step =
          sm::AngularStep(submap.global_points, o.global_resolution_m, o.angular_step_rad);
      coarse = sm::BranchAndBoundMatch(*map.fine, submap.search_points, coarse.pose,
                                       {2.0 * o.global_resolution_m, 2.0 * step, 0.0}, 0.0, &stats);
      c.scored += stats.scored_candidates;
    }
  } else {
    coarse =
        sm::BranchAndBoundMatch(*map.fine, submap.search_points, *predicted,
                                {o.local_window_m, o.local_window_rad, 0.0}, o.min_score, &stats);
    c.scored = stats.scored_candidates;
  }
  if (!coarse.found) {
    c.reason = std::string("rejected: no pose scores ") + Fixed(o.min_score, 2) + " or more " +
               (predicted == nullptr ? "anywhere on the map" : "near the agreed place");
    return;
  }
  c.found = true;
  const sm::LikelihoodField& field = map.fine->base();
  sm::RefineResult fine = sm::Refine(field, submap.refine_points, coarse.pose, coarse.pose, {});
  c.map_from_anchor = fine.pose;
  c.score = sm::Score(field, submap.refine_points, fine.pose);
  const double coarse_score = sm::Score(field, submap.refine_points, coarse.pose);
  if (c.score < coarse_score) {  // the refinement must not make the fit worse
    c.map_from_anchor = coarse.pose;
    c.score = coarse_score;
    fine.hessian = sm::ScoreHessian(field, submap.refine_points, coarse.pose);
  }
  c.hit_ratio = sm::HitRatio(field, submap.refine_points, c.map_from_anchor);
  const sm::Degeneracy d = sm::DetectDegeneracy(fine.hessian, o.degenerate_ratio);
  c.degenerate = d.degenerate;
  c.information = sm::MatchInformation(fine, o.information_scale);
  if (c.score < o.min_score) {
    c.reason = "rejected: score " + Fixed(c.score, 3) + " below " + Fixed(o.min_score, 2);
  } else if (c.hit_ratio < o.min_hit_ratio) {
    c.reason =
        "rejected: hit ratio " + Fixed(c.hit_ratio, 3) + " below " + Fixed(o.min_hit_ratio, 2);
  } else if (c.degenerate) {
    c.reason = "rejected: degenerate fit (Hessian eigenvalue ratio " + Fixed(d.ratio, 3) +
               " below " + Fixed(o.degenerate_ratio, 2) +
               "): its place along the corridor is not determined";
  }
}

}  // namespace strata::align
