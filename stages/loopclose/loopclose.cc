#include "stages/loopclose/loopclose.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <thread>
#include <tuple>
#include <unordered_map>

#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "common/progress.h"
#include "common/version.h"
#include "core/scan_matching/scan_matching.h"
#include "stages/match/match.h"

namespace strata::loopclose {
namespace fs = std::filesystem;
namespace sm = scan_matching;

namespace {

struct Submap {
  std::vector<size_t> nodes;  // indices into the sorted node list
  size_t anchor = 0;
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double extent_m = 0.0;  // largest distance of a node from the centre
  double s_first = 0.0, s_last = 0.0, s_anchor = 0.0;
};

// A uniform grid over the plane holding submap indices by their centre.
class SpatialIndex {
 public:
  explicit SpatialIndex(double cell_m) : cell_m_(cell_m) {}
  void Insert(const Eigen::Vector2d& p, int value) {
    cells_[Key(Cell(p.x()), Cell(p.y()))].push_back(value);
  }
  // Values whose point may lie within `radius` of `p` (a superset; sorted, unique).
  std::vector<int> Near(const Eigen::Vector2d& p, double radius) const {
    std::vector<int> out;
    const int64_t x0 = Cell(p.x() - radius), x1 = Cell(p.x() + radius);
    const int64_t y0 = Cell(p.y() - radius), y1 = Cell(p.y() + radius);
    for (int64_t y = y0; y <= y1; ++y) {
      for (int64_t x = x0; x <= x1; ++x) {
        const auto it = cells_.find(Key(x, y));
        if (it != cells_.end()) out.insert(out.end(), it->second.begin(), it->second.end());
      }
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }

 private:
  int64_t Cell(double v) const { return static_cast<int64_t>(std::floor(v / cell_m_)); }
  static uint64_t Key(int64_t x, int64_t y) {
    return (static_cast<uint64_t>(x) << 32) ^ (static_cast<uint64_t>(y) & 0xffffffffu);
  }
  double cell_m_;
  std::unordered_map<uint64_t, std::vector<int>> cells_;
};

std::string Fixed(double v, int digits = 3) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
  return buf;
}

}  // namespace

LaserResult CloseLoops(const posegraph::Graph& graph, const log::LaserCalibration& laser,
                       const std::vector<log::LaserScan>& scans, const LaserOptions& o) {
  LaserResult result;
  result.graph = graph;
  if (!graph.is_se2()) throw Error("loopclose: expected an SE(2) graph");
  // Nodes in scan order.
  std::vector<const posegraph::Node*> nodes;
  for (const auto& n : graph.nodes) nodes.push_back(&n);
  std::sort(nodes.begin(), nodes.end(), [](auto* a, auto* b) { return a->id < b->id; });
  const size_t n = nodes.size();
  if (n == 0) return result;
  for (const auto* node : nodes) {
    if (node->id < 0 || node->id >= static_cast<int64_t>(scans.size())) {
      throw Error("loopclose: node " + std::to_string(node->id) +
                  " is not a scan index of the log");
    }
    if (node->stamp && std::abs(*node->stamp - scans[node->id].stamp) > 1e-6) {
      throw Error("loopclose: node " + std::to_string(node->id) +
                  " does not have the stamp of its scan: the graph was not built from this log");
    }
  }
  const sm::ScanGeometry geometry = match::ScanGeometryOf(laser);

  std::vector<sm::Points> points(n);
  std::vector<double> s(n, 0.0);  // trajectory length from the first node
  for (size_t k = 0; k < n; ++k) {
    points[k] = sm::ScanToPoints(scans[nodes[k]->id].ranges, geometry, o.max_range_m);
    if (k > 0) {
      s[k] = s[k - 1] + (nodes[k]->pose2.translation() - nodes[k - 1]->pose2.translation()).norm();
    }
  }

  // Submaps.
  std::vector<Submap> submaps;
  const size_t per = static_cast<size_t>(std::max(2, o.submap_nodes));
  // A submap ends after `submap_nodes` keyframes or `submap_length_m` of trajectory (at least
  // two keyframes): the front-end poses it is built from bend over long stretches, and a query
  // matched to a bent submap's far end inherits the bend relative to the anchor.
  for (size_t first = 0; first < n;) {
    Submap m;
    size_t end = first;
    while (end < n && end - first < per &&
           (end - first < 2 || o.submap_length_m <= 0 || s[end] - s[first] <= o.submap_length_m)) {
      ++end;
    }
    for (size_t k = first; k < end; ++k) m.nodes.push_back(k);
    first = end;
    m.anchor = m.nodes[m.nodes.size() / 2];
    for (size_t k : m.nodes) m.center += nodes[k]->pose2.translation();
    m.center /= static_cast<double>(m.nodes.size());
    for (size_t k : m.nodes)
      m.extent_m = std::max(m.extent_m, (nodes[k]->pose2.translation() - m.center).norm());
    m.s_first = s[m.nodes.front()];
    m.s_last = s[m.nodes.back()];
    m.s_anchor = s[m.anchor];
    submaps.push_back(std::move(m));
  }
  SpatialIndex index(5.0);
  double max_extent = 0.0;
  for (size_t j = 0; j < submaps.size(); ++j) {
    index.Insert(submaps[j].center, static_cast<int>(j));
    max_extent = std::max(max_extent, submaps[j].extent_m);
  }

  // Multi-resolution stacks on demand, least recently used evicted (one cache per worker: a
  // stack depends only on the submap, so results do not depend on which worker built it).
  auto build_stack = [&](int j) {
    const Submap& m = submaps[j];
    const Pose2 anchor_pose = nodes[m.anchor]->pose2;
    std::vector<sm::Points> scans_anchor;
    for (size_t k : m.nodes) {
      scans_anchor.push_back(sm::Transform(Between(anchor_pose, nodes[k]->pose2), points[k]));
    }
    const sm::LikelihoodField field(scans_anchor, o.resolution_m, o.sigma_m, 1.0, o.max_gap_m);
    return std::make_unique<sm::MultiResolutionField>(field, o.branch_and_bound_depth);
  };
  struct StackCache {
    std::list<int> lru;
    std::map<int, std::unique_ptr<sm::MultiResolutionField>> stacks;
  };
  auto stack_of = [&](StackCache& cache, int j) -> const sm::MultiResolutionField& {
    auto it = cache.stacks.find(j);
    if (it != cache.stacks.end()) {
      cache.lru.remove(j);
      cache.lru.push_front(j);
      return *it->second;
    }
    auto stack = build_stack(j);
    const sm::MultiResolutionField& ref = *stack;
    cache.stacks[j] = std::move(stack);
    cache.lru.push_front(j);
    while (static_cast<int>(cache.lru.size()) > std::max(1, o.cache_submaps)) {
      cache.stacks.erase(cache.lru.back());
      cache.lru.pop_back();
    }
    return ref;
  };

  // Candidates and matches.
  std::vector<size_t> cand_query_index;
  const size_t stride = static_cast<size_t>(std::max(1, o.query_stride));
  for (size_t k = 0; k < n; k += stride) {
    const Eigen::Vector2d q = nodes[k]->pose2.translation();
    const std::vector<int> near = index.Near(q, o.max_radius_m + max_extent);
    std::vector<std::tuple<double, double, int>> chosen;  // (radius, distance, submap)
    for (int j : near) {
      const Submap& m = submaps[j];
      if (m.s_last > s[k] - o.min_travel_m) continue;  // earlier submaps only, far enough back
      const double travel = s[k] - m.s_anchor;
      const double radius = std::min(o.max_radius_m, o.base_radius_m + o.radius_per_m * travel);
      const double distance = (q - m.center).norm();
      if (distance > radius + m.extent_m) continue;
      // The part of the drift model's radius the capped search does not cover: beyond the caps
      // the true pose is often outside the window (a search that costs the most and fails most).
      const double uncovered =
          std::max(0.0, o.base_radius_m + o.radius_per_m * travel - o.max_radius_m);
      chosen.emplace_back(distance + o.uncovered_drift_weight * uncovered, distance, j);
    }
    // The nearest submaps, those whose drift outgrows the caps ranked as if farther: ranking by
    // distance alone picks passes from anywhere in the log, whose windows, share of failed
    // searches and branch-and-bound cost per query grow with the length of the log.
    std::sort(chosen.begin(), chosen.end());
    if (static_cast<int>(chosen.size()) > o.max_candidates_per_query) {
      chosen.resize(std::max(0, o.max_candidates_per_query));
    }
    std::sort(chosen.begin(), chosen.end(),
              [](const auto& a, const auto& b) { return std::get<2>(a) < std::get<2>(b); });
    for (const auto& [window, distance, j] : chosen) {
      const Submap& m = submaps[j];
      const double travel = s[k] - m.s_anchor;
      const double radius = std::min(o.max_radius_m, o.base_radius_m + o.radius_per_m * travel);
      Candidate c;
      c.query = nodes[k]->id;
      c.submap = j;
      c.anchor = nodes[m.anchor]->id;
      c.first = nodes[m.nodes.front()]->id;
      c.last = nodes[m.nodes.back()]->id;
      c.initial = Between(nodes[m.anchor]->pose2, nodes[k]->pose2);
      c.radius_m = radius;
      c.angle_rad = std::min(o.max_angle_rad, o.base_angle_rad + o.angle_per_m * travel);
      result.candidates.push_back(c);
      cand_query_index.push_back(k);
    }
  }
  auto match_candidate = [&](StackCache& cache, size_t ci) {
    Candidate& c = result.candidates[ci];
    const size_t k = cand_query_index[ci];
    const sm::Points search_points = sm::VoxelFilter(points[k], o.search_voxel_m);
    const sm::Points refine_points = sm::VoxelFilter(points[k], o.refine_voxel_m);
    if (refine_points.size() < 20) {
      c.reason = "rejected: fewer than 20 points in the query scan";
      return;
    }
    const sm::MultiResolutionField& stack = stack_of(cache, c.submap);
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
  const size_t total = result.candidates.size();
  std::vector<size_t> order(total);
  for (size_t i = 0; i < total; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return result.candidates[a].submap < result.candidates[b].submap;
  });
  std::atomic<size_t> next_chunk{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    StackCache cache;
    try {
      for (;;) {
        const size_t first = next_chunk.fetch_add(1) * kChunk;
        if (first >= total) break;
        for (size_t i = first; i < std::min(total, first + kChunk); ++i) {
          match_candidate(cache, order[i]);
        }
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
    }
  };
  const int threads =
      std::max(1, std::min<int>(o.threads, static_cast<int>((total + kChunk - 1) / kChunk)));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);

  // Acceptance: thresholds, then strong score or a consistent partner.
  std::unordered_map<int64_t, size_t> node_index;
  for (size_t k = 0; k < n; ++k) node_index[nodes[k]->id] = k;
  const bool reject_degenerate = o.degenerate == "reject";
  const bool weak_axis_only = o.degenerate == "weak-axis";
  auto passes = [&](const Candidate& c) {
    return c.found && c.score >= o.min_score && c.hit_ratio >= o.min_hit_ratio &&
           !(reject_degenerate && c.degenerate);
  };
  // Partners have both ends within consistency_nodes keyframes: the passing candidates sorted
  // by query index, each compared with those whose query lies within that many (not all pairs:
  // a 60-minute log has thousands of candidates).
  std::vector<size_t> passing;  // candidate indices
  std::vector<size_t> query_of(result.candidates.size()), anchor_of(result.candidates.size());
  for (size_t i = 0; i < result.candidates.size(); ++i) {
    const Candidate& c = result.candidates[i];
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
    Candidate& c1 = result.candidates[passing[p1]];
    const size_t q1 = query_of[passing[p1]], a1 = anchor_of[passing[p1]];
    while (static_cast<int64_t>(query_of[passing[lo]]) < static_cast<int64_t>(q1) - window) ++lo;
    for (size_t p2 = lo; p2 < passing.size(); ++p2) {
      if (static_cast<int64_t>(query_of[passing[p2]]) > static_cast<int64_t>(q1) + window) break;
      if (p2 == p1) continue;
      const Candidate& c2 = result.candidates[passing[p2]];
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
  for (Candidate& c : result.candidates) {
    if (!c.found) continue;
    if (c.score < o.min_score) {
      c.reason = "rejected: refined score " + Fixed(c.score) + " < " + Fixed(o.min_score, 2);
    } else if (c.hit_ratio < o.min_hit_ratio) {
      c.reason = "rejected: hit ratio " + Fixed(c.hit_ratio) + " < " + Fixed(o.min_hit_ratio, 2);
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
    } else if (c.score >= o.strong_score) {
      c.accepted = true;
      c.reason = "accepted: strong score " + Fixed(c.score) + " >= " + Fixed(o.strong_score, 2) +
                 " (no consistent partner)";
    } else {
      c.reason = "rejected: score " + Fixed(c.score) + " < strong " + Fixed(o.strong_score, 2) +
                 " and no consistent partner";
    }
    if (c.accepted && c.degenerate && weak_axis_only) {
      c.reason += "; degenerate (corridor): no information along its axis";
    }
    if (!c.accepted) continue;
    posegraph::Edge e;
    e.from = c.anchor;
    e.to = c.query;
    e.kind = posegraph::EdgeKind::kLoop;
    e.switchable = true;
    e.measurement2 = c.measured;
    e.information2 = c.information;
    result.graph.edges.push_back(e);
    ++result.accepted;
  }
  return result;
}

namespace {

Json PoseJson(const Pose2& p) { return Json::array({p.x, p.y, p.yaw}); }

Json AuditJson(const LaserResult& r, const LaserOptions& o) {
  Json candidates = Json::array();
  for (const Candidate& c : r.candidates) {
    Json j = {{"query", c.query},
              {"submap", c.submap},
              {"anchor", c.anchor},
              {"submap_nodes", Json::array({c.first, c.last})},
              {"initial", PoseJson(c.initial)},
              {"search_radius_m", c.radius_m},
              {"search_angle_rad", c.angle_rad},
              {"found", c.found}};
    if (c.found) {
      j["measured"] = PoseJson(c.measured);
      j["correction_m"] = std::hypot(c.measured.x - c.initial.x, c.measured.y - c.initial.y);
      j["correction_rad"] = NormalizeAngle(c.measured.yaw - c.initial.yaw);
      j["score"] = c.score;
      j["hit_ratio"] = c.hit_ratio;
      j["inliers"] = c.hit_ratio;
      j["degenerate"] = c.degenerate;
      if (c.degenerate) j["weak_axis"] = Json::array({c.weak_axis.x(), c.weak_axis.y()});
      j["consistent_partners"] = c.consistent_partners;
    }
    j["branch_and_bound_scored"] = c.scored;
    j["accepted"] = c.accepted;
    j["reason"] = c.reason;
    candidates.push_back(std::move(j));
  }
  return Json{{"format", kAuditFormat},
              {"version", kAuditVersion},
              {"sensor", "laser"},
              {"candidates_total", r.candidates.size()},
              {"accepted", r.accepted},
              {"min_score", o.min_score},
              {"min_hit_ratio", o.min_hit_ratio},
              {"strong_score", o.strong_score},
              {"candidates", std::move(candidates)}};
}

Json LaserOptionsJson(const LaserOptions& o) {
  return Json{{"submap_nodes", o.submap_nodes},
              {"submap_length_m", o.submap_length_m},
              {"max_range_m", o.max_range_m},
              {"resolution_m", o.resolution_m},
              {"sigma_m", o.sigma_m},
              {"max_gap_m", o.max_gap_m},
              {"branch_and_bound_depth", o.branch_and_bound_depth},
              {"search_voxel_m", o.search_voxel_m},
              {"refine_voxel_m", o.refine_voxel_m},
              {"query_stride", o.query_stride},
              {"min_travel_m", o.min_travel_m},
              {"base_radius_m", o.base_radius_m},
              {"radius_per_m", o.radius_per_m},
              {"max_radius_m", o.max_radius_m},
              {"base_angle_rad", o.base_angle_rad},
              {"angle_per_m", o.angle_per_m},
              {"max_angle_rad", o.max_angle_rad},
              {"angular_step_rad", o.angular_step_rad},
              {"max_candidates_per_query", o.max_candidates_per_query},
              {"min_score", o.min_score},
              {"min_hit_ratio", o.min_hit_ratio},
              {"strong_score", o.strong_score},
              {"consistency_nodes", o.consistency_nodes},
              {"consistency_m", o.consistency_m},
              {"consistency_rad", o.consistency_rad},
              {"information_scale", o.information_scale},
              {"degenerate_ratio", o.degenerate_ratio},
              {"degenerate", o.degenerate},
              {"degenerate_min_partners", o.degenerate_min_partners},
              {"uncovered_drift_weight", o.uncovered_drift_weight},
              {"cache_submaps", o.cache_submaps}};
}

}  // namespace

LaserResult Run(const Options& options, const std::string& tool) {
  const log::LogReader reader(options.log);
  const std::string sensor =
      match::ResolveSensor(options.sensor, reader.info(), reader.manifest_path());
  if (sensor != "laser") {
    throw UsageError("this build of strata-loopclose has no visual loop closure (--sensor " +
                     sensor + ")");
  }
  const std::string& dg = options.laser.degenerate;
  if (dg != "weak-axis" && dg != "reject" && dg != "accept") {
    throw UsageError("--degenerate-loops must be weak-axis, reject or accept, not '" + dg + "'");
  }
  if (!(options.laser.uncovered_drift_weight >= 0)) {
    throw UsageError("--uncovered-drift-weight must not be negative");
  }
  const posegraph::Graph graph = posegraph::ReadGraphFolder(options.graph);
  const std::vector<log::LaserScan> scans = reader.ReadScans();
  Progress progress(tool, "keyframes", graph.nodes.size());
  LaserResult result = CloseLoops(graph, *reader.info().laser, scans, options.laser);
  progress.Finish();
  EnsureWritableDirectory(options.out);
  WriteJsonFile(options.out / "loops.json", AuditJson(result, options.laser));
  Manifest manifest;
  manifest.tool = tool;
  manifest.tool_version = kVersion;
  manifest.AddInput(options.out, ManifestDir(options.graph) / "manifest.json", "graph");
  manifest.AddInput(options.out, reader.manifest_path(), "log");
  manifest.options = {{"sensor", "laser"}, {"laser", LaserOptionsJson(options.laser)}};
  manifest.AddFile(options.out, "loop_audit", "loops.json");
  // The keyframe table travels with the graph.
  const fs::path keyframes = ManifestDir(options.graph) / "keyframes.txt";
  if (fs::exists(keyframes)) {
    WriteFileAtomic(options.out / "keyframes.txt", ReadFileText(keyframes));
    manifest.AddFile(options.out, "keyframes", "keyframes.txt");
  }
  manifest.extra["loops"] = {{"candidates", result.candidates.size()},
                             {"accepted", result.accepted}};
  manifest.extra["node_ids"] = "scan index in the log";
  posegraph::WriteGraphFolder(options.out, result.graph, manifest);
  return result;
}

}  // namespace strata::loopclose
