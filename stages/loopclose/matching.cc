#include "stages/loopclose/matching.h"

#include <algorithm>
#include <list>
#include <map>
#include <memory>

#include "common/parallel.h"
#include "core/scan_matching/scan_matching.h"
#include "stages/loopclose/candidates.h"

namespace strata::loopclose {
namespace sm = scan_matching;

namespace {

// Multi-resolution stacks on demand, least recently used evicted (one cache per worker: a
// stack depends only on the submap, so results do not depend on which worker built it).
struct StackCache {
  std::list<int> lru;
  std::map<int, std::unique_ptr<sm::MultiResolutionField>> stacks;
};

const sm::MultiResolutionField& StackOf(const Keyframes& keyframes, const Submap& submap, int j,
                                        const LaserOptions& o, StackCache& cache) {
  auto it = cache.stacks.find(j);
  if (it != cache.stacks.end()) {
    cache.lru.remove(j);
    cache.lru.push_front(j);
    return *it->second;
  }
  auto stack = BuildStack(keyframes, submap, o);
  const sm::MultiResolutionField& ref = *stack;
  cache.stacks[j] = std::move(stack);
  cache.lru.push_front(j);
  while (static_cast<int>(cache.lru.size()) > std::max(1, o.cache_submaps)) {
    cache.stacks.erase(cache.lru.back());
    cache.lru.pop_back();
  }
  return ref;
}

}  // namespace

void MatchCandidates(const Keyframes& keyframes, const std::vector<Submap>& submaps,
                     const std::vector<size_t>& query_index, const LaserOptions& o,
                     std::vector<Candidate>* candidates_out) {
  std::vector<Candidate>& candidates = *candidates_out;
  const std::vector<sm::Points>& points = keyframes.points;
  auto match_candidate = [&](StackCache& cache, size_t ci) {
    Candidate& c = candidates[ci];
    const size_t k = query_index[ci];
    const sm::Points search_points = sm::VoxelFilter(points[k], o.search_voxel_m);
    const sm::Points refine_points = sm::VoxelFilter(points[k], o.refine_voxel_m);
    if (refine_points.size() < 20) {
      c.reason = "rejected: fewer than 20 points in the query scan";
      return;
    }
    const sm::MultiResolutionField& stack =
        StackOf(keyframes, submaps[c.submap], c.submap, o, cache);
    sm::BranchAndBoundStats stats;
    const sm::MatchResult coarse =
        sm::BranchAndBoundMatch(stack, search_points, c.initial,
                                {c.radius_m, c.angle_rad, o.angular_step_rad}, o.min_score, &stats);
    c.scored = stats.scored_candidates;
    if (!coarse.found) {
      c.reason = "rejected: no pose scores " + Fixed(o.min_score, 2) + " or more in the window";
      return;
    }
    c.found = true;
    const sm::LikelihoodField& field = stack.base();
    sm::RefineResult fine = sm::Refine(field, refine_points, coarse.pose, coarse.pose, {});
    c.measured = fine.pose;
    c.score = sm::Score(field, refine_points, fine.pose);
    const double coarse_score = sm::Score(field, refine_points, coarse.pose);
    if (c.score < coarse_score) {  // the refinement must not make the fit worse
      c.measured = coarse.pose;
      c.score = coarse_score;
      fine.hessian = sm::ScoreHessian(field, refine_points, coarse.pose);
    }
    c.hit_ratio = sm::HitRatio(field, refine_points, c.measured);
    const sm::Degeneracy d = sm::DetectDegeneracy(fine.hessian, o.degenerate_ratio);
    c.degenerate = d.degenerate;
    if (d.degenerate) c.weak_axis = d.weak_axis;
    Eigen::Matrix3d info = sm::MatchInformation(fine, o.information_scale);
    if (d.degenerate && o.degenerate != "accept") info = sm::WithoutWeakAxis(info, d.weak_axis);
    c.information = sm::InformationInFrame(info, c.measured.yaw);
  };
  // Candidates in submap order (a stack is built once per chunk instead of once per lap that
  // revisits the place: with many laps the nearest submaps of consecutive queries come from
  // different laps), in chunks of 16, on `threads` workers; each candidate's result depends
  // only on its own inputs, so the output is the same for any count and any order.
  constexpr size_t kChunk = 16;
  const size_t total = candidates.size();
  std::vector<size_t> order(total);
  for (size_t i = 0; i < total; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return candidates[a].submap < candidates[b].submap; });
  const size_t chunks = (total + kChunk - 1) / kChunk;
  std::vector<StackCache> caches(ParallelWorkers(chunks, o.threads));  // one per worker
  ParallelFor(chunks, o.threads, [&](int worker, size_t chunk) {
    for (size_t i = chunk * kChunk; i < std::min(total, (chunk + 1) * kChunk); ++i) {
      match_candidate(caches[worker], order[i]);
    }
  });
}

}  // namespace strata::loopclose
