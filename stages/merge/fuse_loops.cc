// FuseLoops and LoopAuditJson of visual_merge.h: the loops of both sensors in the fused graph.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "common/error.h"
#include "common/file_io.h"
#include "common/progress.h"
#include "core/posegraph_solver/costs.h"
#include "core/posegraph_solver/solver.h"
#include "stages/merge/variance_components.h"
#include "stages/merge/visual_merge.h"

namespace strata::merge {
namespace fs = std::filesystem;

namespace {

std::string Fixed(double v, int digits = 3) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", digits, v);
  return buffer;
}

// The keyframe nearest in stamp, or -1 beyond max_gap_s.
long NearestKeyframe(const std::vector<features::Keyframe>& kfs, double stamp, double max_gap_s) {
  const auto it =
      std::lower_bound(kfs.begin(), kfs.end(), stamp,
                       [](const features::Keyframe& k, double s) { return k.stamp < s; });
  long best = -1;
  double gap = max_gap_s;
  for (auto c : {it, it == kfs.begin() ? it : it - 1}) {
    if (c == kfs.end()) continue;
    if (std::abs(c->stamp - stamp) <= gap) {
      gap = std::abs(c->stamp - stamp);
      best = c - kfs.begin();
    }
  }
  return best;
}

// The robust solve of the whole graph; each loop in it gets its χ² at the solution and is kept
// when that passes the solver's gate (the χ² quantile, or 50 times the loops' median χ² when
// lower: core/posegraph_solver/solver.cc).
// Returns the solved graph; *set_aside (when given) marks every switchable edge (loops and
// visual pairs) above the gate.
posegraph::Graph ScoreLoops(const posegraph::Graph& graph, const std::vector<size_t>& edge_of,
                            const LoopCheckOptions& options, std::vector<LoopRecord>* loops,
                            std::vector<bool>* set_aside = nullptr) {
  posegraph::Graph solved = graph;
  posegraph_solver::SolveOptions solve;
  solve.robust = posegraph_solver::Robust::kDcs;
  solve.outlier_chi2 = options.outlier_chi2;
  Progress silent = Progress::Silent();
  posegraph_solver::Solve(solved, solve, silent);
  std::vector<double> chi2(solved.edges.size(), 0.0), switchable;
  for (size_t k = 0; k < solved.edges.size(); ++k) {
    const posegraph::Edge& e = solved.edges[k];
    if (!e.switchable) continue;
    chi2[k] = posegraph_solver::EdgeChi2(solved, e, solved.nodes[solved.IndexOf(e.from)],
                                         solved.nodes[solved.IndexOf(e.to)]);
    switchable.push_back(chi2[k]);
  }
  double gate = options.outlier_chi2;
  if (!switchable.empty()) {
    std::nth_element(switchable.begin(), switchable.begin() + switchable.size() / 2,
                     switchable.end());
    gate = std::min(gate, 50.0 * switchable[switchable.size() / 2]);
  }
  if (set_aside != nullptr) {
    set_aside->assign(solved.edges.size(), false);
    for (size_t k = 0; k < solved.edges.size(); ++k) {
      (*set_aside)[k] = solved.edges[k].switchable && chi2[k] > gate;
    }
  }
  for (size_t k = 0; k < loops->size(); ++k) {
    LoopRecord& r = (*loops)[k];
    if (!r.in_graph) continue;
    const posegraph::Edge& e = solved.edges[edge_of[k]];
    r.chi2 = posegraph_solver::EdgeChi2(solved, e, solved.nodes[solved.IndexOf(e.from)],
                                        solved.nodes[solved.IndexOf(e.to)]);
    if (r.chi2 <= gate) {
      r.outcome = "kept";
      r.reason = "kept: chi2 " + Fixed(r.chi2) + " at the robust solution of the fused graph";
    } else {
      r.outcome = "down-weighted";
      r.reason = "down-weighted: chi2 " + Fixed(r.chi2) + " at the robust solution of the fused " +
                 "graph, above the gate " + Fixed(gate) + " (set aside by DCS)";
    }
    r.reason += "; " + std::string(r.sensor == "laser" ? "camera " : "laser ") +
                VerdictName(r.other.verdict);
  }
  return solved;
}

// The variance components of the fused graph's noise models (variance_components.h), estimated
// over the edges the robust solve kept and applied to every edge of each model.
VarianceResult WeighSensors(posegraph::Graph solved, const std::vector<EdgeModel>& model,
                            const std::vector<bool>& set_aside, const VarianceOptions& options,
                            posegraph::Graph* graph) {
  std::vector<std::string> names;
  for (int m = 0; m < kEdgeModels; ++m) names.push_back(EdgeModelName(static_cast<EdgeModel>(m)));
  std::vector<int> group_of(graph->edges.size());
  std::vector<bool> use(graph->edges.size(), true);
  for (size_t k = 0; k < graph->edges.size(); ++k) {
    group_of[k] = model[k];
    use[k] = !set_aside[k];
  }
  const VarianceResult result = EstimateVarianceComponents(solved, group_of, use, names, options);
  for (size_t k = 0; k < graph->edges.size(); ++k) {
    graph->edges[k].information2 = solved.edges[k].information2;
  }
  return result;
}

Json PoseJson(const Pose2& p) { return Json::array({p.x, p.y, p.yaw}); }

Json FusionJson(const LoopRecord& r) {
  Json j = {{"laser_nodes", Json::array({r.from_node, r.to_node})}};
  if (r.from_node >= 0 && r.to_node >= 0) j["measured"] = PoseJson(r.measurement);
  Json other = {{"sensor", r.sensor == "laser" ? "visual" : "laser"},
                {"verdict", VerdictName(r.other.verdict)},
                {"detail", r.other.detail}};
  if (r.sensor == "visual") {
    other["hit_ratio"] = r.other.hit_ratio;
    other["free_share"] = r.other.free_share;
    other["drift_m"] = r.other.drift_m;
    other["drift_rad"] = r.other.drift_rad;
    other["travel_m"] = r.other.travel_m;
    other["drift_window_m"] = r.other.window_m;
    other["drift_window_rad"] = r.other.window_rad;

  } else {
    other["inliers"] = r.other.inliers;
    other["view_overlap"] = r.other.view_overlap;
  }
  other["correction_m"] = r.other.correction_m;
  other["correction_rad"] = r.other.correction_rad;
  j["other_sensor"] = std::move(other);
  j["in_graph"] = r.in_graph;
  if (r.in_graph) j["robust_chi2"] = r.chi2;
  j["outcome"] = r.outcome;
  return j;
}

// A loop closer's audit (loops.json in a stage folder), when there is one.
Json ReadAudit(const fs::path& dir) {
  const fs::path path = ManifestDir(dir) / "loops.json";
  if (!fs::exists(path)) return Json();
  Json audit = ReadJsonFile(path);
  const std::string format = JsonString(audit, "format", path);
  const int64_t version = JsonInteger(audit, "version", path);
  if (format != "strata.loop_audit" || version != 1) {
    throw ErrorInFile(path, "expected strata.loop_audit version 1, got " + format + " version " +
                                std::to_string(version));
  }
  JsonArray(audit, "candidates", path);
  return audit;
}

}  // namespace

void FuseLoops(const Options& options, const LoopContext& context, Result* result) {
  posegraph::Graph& g = result->graph;
  const auto& kfs = context.file->keyframes;
  const log::LogReader& reader = *context.reader;
  if (!reader.info().laser) {
    throw ErrorInFile(reader.manifest_path(), "the log has no laser scans to check loops with");
  }
  const std::vector<log::LaserScan> scans = reader.ReadScans();
  const LaserEvidence laser(g, *reader.info().laser, scans, options.loops);
  std::map<int64_t, double> node_stamp;
  for (const posegraph::Node& n : g.nodes) node_stamp[n.id] = *n.stamp;
  std::vector<LoopRecord>& loops = result->loops;
  std::vector<size_t> edge_of;  // per loop record: its edge in the fused graph

  // The laser graph's loops, checked by the camera.
  std::vector<posegraph::Edge> edges;
  std::vector<EdgeModel> models;
  for (size_t k = 0; k < g.edges.size(); ++k) {
    const posegraph::Edge& e = g.edges[k];
    if (k >= context.laser_edges || e.kind != posegraph::EdgeKind::kLoop) {
      edges.push_back(e);
      models.push_back(result->edge_model[k]);
      continue;
    }
    LoopRecord r;
    r.sensor = "laser";
    r.from = r.from_node = e.from;
    r.to = r.to_node = e.to;
    r.measurement = e.measurement2;
    r.information = e.information2;
    const double s_a = node_stamp[e.from], s_b = node_stamp[e.to];
    const long i = NearestKeyframe(kfs, s_a, options.max_stamp_gap_s);
    const long j = NearestKeyframe(kfs, s_b, options.max_stamp_gap_s);
    if (i < 0 || j < 0 || i == j) {
      r.other.detail = "camera: no keyframe within " + Fixed(options.max_stamp_gap_s) + " s";
    } else {
      const Pose2 laser_ij = context.odometry(kfs[i].stamp, s_a) * e.measurement2 *
                             context.odometry(s_b, kfs[j].stamp);
      r.other = CameraCheck(kfs[i], kfs[j], context.file->intrinsics, context.base_from_camera,
                            laser_ij, options.visual, options.loops);
    }
    if (r.other.verdict == Verdict::kContradicts) {
      r.outcome = "rejected";
      r.reason = "rejected: the camera contradicts it (" + r.other.detail + ")";
      edge_of.push_back(0);
    } else {
      r.in_graph = true;
      edge_of.push_back(edges.size());
      edges.push_back(e);
      models.push_back(result->edge_model[k]);
    }
    loops.push_back(r);
  }
  g.edges = std::move(edges);
  result->edge_model = std::move(models);

  // The visual loops, attached to the laser nodes as the pairs are and checked by the laser.
  if (!options.visual_loops.empty()) {
    const posegraph::Graph vg = posegraph::ReadGraphFolder(options.visual_loops);
    const fs::path manifest = ManifestDir(options.visual_loops) / "manifest.json";
    if (vg.is_se2()) throw ErrorInFile(manifest, "visual loops must be an SE(3) graph");
    std::map<int64_t, size_t> index;
    for (size_t k = 0; k < kfs.size(); ++k) index[kfs[k].node_id] = k;
    for (const posegraph::Edge& e : vg.edges) {
      if (e.kind != posegraph::EdgeKind::kLoop) continue;
      const auto fi = index.find(e.from), ti = index.find(e.to);
      if (fi == index.end() || ti == index.end()) {
        throw ErrorInFile(manifest, "loop " + std::to_string(e.from) + " -> " +
                                        std::to_string(e.to) +
                                        ": keyframe missing from the extract folder");
      }
      LoopRecord r;
      r.sensor = "visual";
      r.from = e.from;
      r.to = e.to;
      const size_t i = fi->second, j = ti->second;
      edge_of.push_back(0);
      const long apart = std::abs(static_cast<long>(j) - static_cast<long>(i));
      posegraph::Edge le;
      if (apart <= options.visual.window) {
        r.outcome = "skipped";
        r.reason = "skipped: keyframes " + std::to_string(apart) +
                   " apart, a pair of the pair window (not a loop)";
      } else if (!context.attach(kfs[i].stamp, kfs[j].stamp, e.measurement3, e.information3,
                                 Eigen::Isometry3d::Identity(), &r.from_node, &r.to_node, &le,
                                 &r.reason)) {
        r.outcome = "skipped";
        r.reason = "skipped: " + r.reason;
      } else {
        r.other = laser.Check(le.from, le.to, le.measurement2);
        r.measurement = le.measurement2;
        r.information = le.information2;
        if (r.other.verdict == Verdict::kContradicts) {
          r.outcome = "rejected";
          r.reason = "rejected: the laser scans contradict it (" + r.other.detail + ")";
        } else {
          le.kind = posegraph::EdgeKind::kLoop;
          le.switchable = true;
          r.in_graph = true;
          edge_of.back() = g.edges.size();
          g.edges.push_back(le);
          result->edge_model.push_back(EdgeModel::kVisualLoop);
        }
      }
      loops.push_back(r);
    }
  }
  std::vector<bool> set_aside;
  posegraph::Graph solved = ScoreLoops(g, edge_of, options.loops, &loops, &set_aside);
  if (options.variance_components) {
    result->variance =
        WeighSensors(std::move(solved), result->edge_model, set_aside, options.variance, &g);
    // The loops' and pairs' outcomes under the new weights.
    ScoreLoops(g, edge_of, options.loops, &loops, &set_aside);
  }
  result->set_aside = std::move(set_aside);
}

Json LoopAuditJson(const Options& options, const Result& result) {
  // Loop records by (sensor, from, to), each claimed by at most one candidate.
  std::map<std::tuple<std::string, int64_t, int64_t>, size_t> records;
  for (size_t k = 0; k < result.loops.size(); ++k) {
    const LoopRecord& r = result.loops[k];
    records.emplace(std::make_tuple(r.sensor, r.from, r.to), k);
  }
  std::vector<bool> listed(result.loops.size(), false);
  Json candidates = Json::array();
  int kept[2] = {0, 0};
  auto add_audit = [&](const fs::path& dir, const std::string& sensor, const char* from_key,
                       Json* summary) {
    const Json audit = ReadAudit(dir);
    if (audit.is_null()) return;
    (*summary)["candidates"] = audit["candidates"].size();
    for (Json c : audit["candidates"]) {
      c["sensor"] = sensor;
      if (c.value("accepted", false) && c.contains(from_key) && c.contains("query")) {
        const auto it =
            records.find({sensor, c[from_key].get<int64_t>(), c["query"].get<int64_t>()});
        if (it != records.end() && !listed[it->second]) {
          listed[it->second] = true;
          const LoopRecord& r = result.loops[it->second];
          c["fusion"] = FusionJson(r);
          c["accepted"] = r.outcome == "kept";
          c["reason"] = c["reason"].get<std::string>() + "; fusion " + r.reason;
        }
      }
      candidates.push_back(std::move(c));
    }
  };
  Json laser_summary = Json::object(), visual_summary = Json::object();
  add_audit(options.laser_graph, "laser", "anchor", &laser_summary);
  if (!options.visual_loops.empty()) {
    add_audit(options.visual_loops, "visual", "match", &visual_summary);
  }
  // Loops in the graphs that no audit lists.
  for (size_t k = 0; k < result.loops.size(); ++k) {
    if (listed[k]) continue;
    const LoopRecord& r = result.loops[k];
    Json c = {{"sensor", r.sensor},      {"source", "graph (in no loop closer's audit)"},
              {"from", r.from},          {"to", r.to},
              {"fusion", FusionJson(r)}, {"accepted", r.outcome == "kept"},
              {"reason", r.reason}};
    candidates.push_back(std::move(c));
  }
  for (const LoopRecord& r : result.loops) {
    if (r.outcome == "kept") ++kept[r.sensor == "laser" ? 0 : 1];
  }
  auto count = [&](const std::string& sensor, const std::string& outcome) {
    return std::count_if(result.loops.begin(), result.loops.end(), [&](const LoopRecord& r) {
      return r.sensor == sensor && r.outcome == outcome;
    });
  };
  for (auto [summary, sensor] : {std::pair{&laser_summary, "laser"}, {&visual_summary, "visual"}}) {
    (*summary)["loops"] = count(sensor, "kept") + count(sensor, "down-weighted") +
                          count(sensor, "rejected") + count(sensor, "skipped");
    for (const char* o : {"kept", "down-weighted", "rejected", "skipped"})
      (*summary)[o] = count(sensor, o);
  }
  return Json{{"format", "strata.loop_audit"}, {"version", 2},
              {"sensor", "laser+visual"},      {"candidates_total", candidates.size()},
              {"accepted", kept[0] + kept[1]}, {"laser", laser_summary},
              {"visual", visual_summary},      {"candidates", std::move(candidates)}};
}

}  // namespace strata::merge
