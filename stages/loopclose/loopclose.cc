#include "stages/loopclose/loopclose.h"

#include <cmath>
#include <optional>
#include <unordered_set>

#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "common/progress.h"
#include "common/version.h"
#include "core/posegraph_solver/solver.h"
#include "formats/keyframes/keyframes.h"
#include "stages/loopclose/acceptance.h"
#include "stages/loopclose/candidates.h"
#include "stages/loopclose/matching.h"
#include "stages/loopclose/revisits.h"
#include "stages/loopclose/submaps.h"

namespace strata::loopclose {
namespace fs = std::filesystem;

namespace {

// One search: candidates from the poses of `graph`, matched and accepted; `result.graph` is
// `graph` plus the loop edges.
LaserResult ClosePass(const posegraph::Graph& graph, const log::LaserCalibration& laser,
                      const std::vector<log::LaserScan>& scans, const LaserOptions& o) {
  LaserResult result;
  result.graph = graph;
  const Keyframes keyframes = KeyframesOf(graph, laser, scans, o);
  if (keyframes.nodes.empty()) return result;
  const std::vector<Submap> submaps = BuildSubmaps(keyframes, o);
  std::vector<size_t> query_index;
  result.candidates = FindCandidates(keyframes, submaps, o, &query_index);
  MatchCandidates(keyframes, submaps, query_index, o, &result.candidates);
  result.accepted = AcceptLoops(keyframes, o, &result.candidates, &result.graph);
  return result;
}

}  // namespace

LaserResult CloseLoops(const posegraph::Graph& graph, const log::LaserCalibration& laser,
                       const std::vector<log::LaserScan>& scans, const LaserOptions& o) {
  if (!graph.is_se2()) throw Error("loopclose: expected an SE(2) graph");
  LaserResult result = ClosePass(graph, laser, scans, o);
  result.searched = graph;
  // Later passes search from the poses the loops found so far give (optimised), where the
  // front end's drift no longer hides the places it revisits. They add the loops of the queries
  // still without one; the loops found before stay (where the first pass closed a place, its
  // submaps from the front end's poses are the more consistent locally).
  for (int pass = 1; pass < o.passes && result.accepted > 0; ++pass) {
    posegraph::Graph searched = result.graph;
    Progress silent = Progress::Silent();
    posegraph_solver::Solve(searched, {}, silent);
    searched.edges = graph.edges;
    std::unordered_set<int64_t> closed;
    for (const Candidate& c : result.candidates) {
      if (c.accepted) closed.insert(c.query);
    }
    LaserResult next = ClosePass(searched, laser, scans, o);
    for (Candidate& c : next.candidates) {
      if (closed.count(c.query) != 0) continue;
      c.pass = pass + 1;
      if (c.accepted) {
        result.graph.edges.push_back(LoopEdge(c));
        ++result.accepted;
      }
      result.candidates.push_back(std::move(c));
    }
    result.searched = std::move(searched);
  }
  return result;
}

namespace {

Json PoseJson(const Pose2& p) { return Json::array({p.x, p.y, p.yaw}); }

Json AuditJson(const LaserResult& r, const LaserOptions& o, const RevisitAudit* revisits) {
  Json candidates = Json::array();
  for (const Candidate& c : r.candidates) {
    Json j = {{"query", c.query},
              {"submap", c.submap},
              {"anchor", c.anchor},
              {"submap_nodes", Json::array({c.first, c.last})},
              {"pass", c.pass},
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
  Json audit = Json{{"format", kAuditFormat},
                    {"version", kAuditVersion},
                    {"sensor", "laser"},
                    {"candidates_total", r.candidates.size()},
                    {"accepted", r.accepted},
                    {"min_score", o.min_score},
                    {"min_hit_ratio", o.min_hit_ratio},
                    {"strong_score", o.strong_score},
                    {"candidates", std::move(candidates)}};
  // With the log's ground truth: the true revisits, covered or not (and why), and the loops
  // checked against the true relative poses.
  if (revisits != nullptr) audit["revisits"] = ToJson(*revisits);
  return audit;
}

}  // namespace

LaserResult Run(const Options& options, const std::string& tool) {
  const log::LogReader reader(options.log);
  const std::string sensor =
      log::ResolveSensor(options.sensor, reader.info(), reader.manifest_path());
  if (sensor != "laser") {
    throw UsageError(options.log.string() +
                     ": the log holds RGB-D frames and no laser scans; visual loop closure reads "
                     "the keyframes strata-extract writes: strata-loopclose GRAPH KEYFRAMES "
                     "--sensor visual");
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
  std::optional<RevisitAudit> revisits;
  if (reader.info().has_ground_truth) {
    const Keyframes keyframes =
        KeyframesOf(result.searched, *reader.info().laser, scans, options.laser);
    revisits = AuditRevisits(keyframes, BuildSubmaps(keyframes, options.laser), result.candidates,
                             reader.ReadGroundTruth(), options.laser);
  }
  EnsureWritableDirectory(options.out);
  WriteJsonFile(options.out / "loops.json",
                AuditJson(result, options.laser, revisits ? &*revisits : nullptr));
  Manifest manifest;
  manifest.tool = tool;
  manifest.tool_version = kVersion;
  manifest.AddInput(options.out, ManifestDir(options.graph) / "manifest.json", "graph");
  manifest.AddInput(options.out, reader.manifest_path(), "log");
  manifest.options = {{"sensor", "laser"}, {"laser", LaserOptionTable().ToJson(options.laser)}};
  manifest.AddFile(options.out, "loop_audit", "loops.json");
  // The keyframe table travels with the graph (read, so a bad one stops here).
  const fs::path keyframes_in = ManifestDir(options.graph) / "keyframes.txt";
  if (fs::exists(keyframes_in)) {
    keyframes::Write(options.out / "keyframes.txt", keyframes::Read(keyframes_in));
    manifest.AddFile(options.out, "keyframes", "keyframes.txt");
  }
  manifest.extra["loops"] = {{"candidates", result.candidates.size()},
                             {"accepted", result.accepted}};
  if (revisits) {
    manifest.extra["metrics"] = {{"loop_recall", revisits->recall},
                                 {"true_revisits", revisits->revisits},
                                 {"false_loops", revisits->false_loops.size()}};
  }
  manifest.extra["node_ids"] = "scan index in the log";
  posegraph::WriteGraphFolder(options.out, result.graph, manifest);
  return result;
}

const cli::OptionTable<LaserOptions>& LaserOptionTable() {
  using L = LaserOptions;
  static const cli::OptionTable<L> table = {
      {"submap_nodes", "--submap-nodes", &L::submap_nodes, "Keyframes per submap, at most"},
      {"submap_length_m", "--submap-length", &L::submap_length_m,
       "Trajectory length a submap spans, at most, m (0: no limit)"},
      {"max_range_m", "--max-range", &L::max_range_m, "Beams beyond are not used, m"},
      {"resolution_m", "--resolution", &L::resolution_m, "Likelihood field cell size, m"},
      {"sigma_m", "--sigma", &L::sigma_m, "Likelihood field kernel, m"},
      {"max_gap_m", "--max-gap", &L::max_gap_m,
       "Consecutive beam points closer are joined in the field, m"},
      {"branch_and_bound_depth", "--branch-and-bound-depth", &L::branch_and_bound_depth,
       "Levels of the multi-resolution stack"},
      {"search_voxel_m", "--search-voxel", &L::search_voxel_m,
       "Thinning of the query scan for the search, m"},
      {"refine_voxel_m", "--refine-voxel", &L::refine_voxel_m,
       "Thinning of the query scan for the refinement, m"},
      {"query_stride", "--query-stride", &L::query_stride, "Every n-th keyframe is a query"},
      {"min_travel_m", "--min-travel", &L::min_travel_m,
       "Submaps nearer along the trajectory are skipped, m"},
      {"base_radius_m", "--base-radius", &L::base_radius_m, "Search radius without drift, m"},
      {"radius_per_m", "--radius-per-m", &L::radius_per_m,
       "Search radius growth per metre travelled"},
      {"max_radius_m", "--max-radius", &L::max_radius_m, "Search radius cap, m"},
      {"base_angle_rad", "--base-angle", &L::base_angle_rad, "Yaw window without drift, rad"},
      {"angle_per_m", "--angle-per-m", &L::angle_per_m,
       "Yaw window growth per metre travelled, rad/m"},
      {"max_angle_rad", "--max-angle", &L::max_angle_rad, "Yaw window cap, rad"},
      {"angular_step_rad", "--angular-step", &L::angular_step_rad,
       "Search step, rad (0: one cell at the farthest point)"},
      {"max_candidates_per_query", "--max-candidates", &L::max_candidates_per_query,
       "Submaps searched per query, the best ranked (0: every one within the radius)"},
      {"submaps_per_visit", "--submaps-per-visit", &L::submaps_per_visit,
       "Submaps searched per visit of the place (a run of consecutive submaps within the "
       "radius), the best ranked (0: every one)"},
      {"min_score", "--min-score", &L::min_score, "Minimum match score"},
      {"min_hit_ratio", "--min-hit-ratio", &L::min_hit_ratio,
       "Minimum fraction of points on surfaces"},
      {"strong_score", "--strong-score", &L::strong_score,
       "Score accepted without a consistent partner"},
      {"strong_max_radius_m", "--strong-max-radius", &L::strong_max_radius_m,
       "A strong score is accepted alone only from a search radius up to this, m (0: any)"},
      {"consistency_nodes", "--consistency-nodes", &L::consistency_nodes,
       "A consistent partner has both ends within this many keyframes"},
      {"independent_partners", "--independent-partners", &L::independent_partners,
       "A consistent partner needs another query and another submap (true|false)"},
      {"consistency_m", "--consistency-m", &L::consistency_m, "Cycle tolerance between loops, m"},
      {"consistency_rad", "--consistency-rad", &L::consistency_rad,
       "Cycle tolerance between loops, rad"},
      {"information_scale", "--information-scale", &L::information_scale,
       "Fit curvature to information factor"},
      {"degenerate_ratio", "--degenerate-ratio", &L::degenerate_ratio,
       "Hessian eigenvalue ratio below which a loop is degenerate"},
      {"degenerate", "--degenerate-loops", &L::degenerate,
       "Degenerate (corridor) loops: weak-axis (kept without information along the corridor), "
       "reject, accept"},
      {"degenerate_min_partners", "--degenerate-min-partners", &L::degenerate_min_partners,
       "Consistent partners a weak-axis (degenerate) loop needs, whatever its score"},
      {"uncovered_drift_weight", "--uncovered-drift-weight", &L::uncovered_drift_weight,
       "Candidate ranking: metres added per metre of drift radius beyond --max-radius (0: by "
       "distance alone)"},
      {"cache_submaps", "--cache-submaps", &L::cache_submaps,
       "Multi-resolution stacks kept in memory per thread"},
      {"passes", "--passes", &L::passes,
       "Loop searches: each after the first from the poses optimised with the loops found "
       "before"}};
  return table;
}

}  // namespace strata::loopclose
