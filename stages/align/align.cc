#include "stages/align/align.h"

#include <algorithm>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>

#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "common/parallel.h"
#include "common/progress.h"
#include "core/scan_matching/consensus.h"
#include "core/scan_matching/likelihood_field.h"
#include "core/scan_matching/refine.h"
#include "formats/posegraph/posegraph.h"
#include "stages/align/audit.h"
#include "stages/align/search.h"
#include "stages/align/session.h"

namespace strata::align {
namespace fs = std::filesystem;
namespace sm = scan_matching;

namespace {

void CheckOptions(const Options& o) {
  if (o.sessions.empty()) throw UsageError("give at least one --session LOG GRAPH");
  if (o.out.empty()) throw UsageError("--out is required");
  auto positive = [](double v, const char* name) {
    if (!(v > 0)) throw UsageError(std::string("--") + name + " must be positive");
  };
  positive(o.submap_length_m, "submap-length");
  positive(o.max_range_m, "max-range");
  positive(o.resolution_m, "resolution");
  positive(o.sigma_m, "sigma");
  positive(o.search_voxel_m, "search-voxel");
  positive(o.global_resolution_m, "global-resolution");
  positive(o.global_sigma_m, "global-sigma");
  positive(o.global_voxel_m, "global-voxel");
  positive(o.refine_voxel_m, "refine-voxel");
  positive(o.consistency_m, "consistency-m");
  positive(o.consistency_rad, "consistency-rad");
  positive(o.information_scale, "information-scale");
  if (o.submap_nodes < 2) throw UsageError("--submap-nodes must be at least 2");
  if (o.branch_and_bound_depth < 1 || o.branch_and_bound_depth > 12) {
    throw UsageError("--depth must lie in [1, 12]");
  }
  if (o.query_stride < 0) throw UsageError("--query-stride must not be negative");
  if (o.min_support < 1) throw UsageError("--min-support must be at least 1");
  if (!(o.max_gap_m >= 0)) throw UsageError("--max-gap must not be negative");
  if (!(o.angular_step_rad >= 0)) throw UsageError("--angular-step must not be negative");
  if (!(o.local_window_m >= 0) || !(o.local_window_rad >= 0)) {
    throw UsageError("--local-window-m and --local-window-rad must not be negative");
  }
  if (!(o.min_score >= 0 && o.min_score <= 1) || !(o.min_hit_ratio >= 0 && o.min_hit_ratio <= 1)) {
    throw UsageError("--min-score and --min-hit-ratio must lie in [0, 1]");
  }
  std::error_code ec;
  const fs::path out = fs::weakly_canonical(o.out, ec);
  for (const SessionInput& s : o.sessions) {
    for (const fs::path& p : {s.log, s.graph}) {
      if (!ec && fs::weakly_canonical(ManifestDir(p), ec) == out) {
        throw UsageError("--out " + o.out.string() + " is an input folder");
      }
    }
  }
}

// The earlier sessions' keyframes in the map frame, for the inter-session edges' first ends.
struct MapNode {
  int64_t joint_id = 0;
  Pose2 pose;
};

int64_t JointId(int session, int64_t local) { return session * kSessionIdStride + local; }

sm::PlacementHypothesis HypothesisOf(const Candidate& c) {
  sm::PlacementHypothesis h;
  h.map_from_anchor = c.map_from_anchor;
  h.session_from_anchor = c.session_from_anchor;
  h.information = c.information;
  h.score = c.score;
  h.travel_m = c.travel_m;
  return h;
}

// Matches the submaps `submaps` of `list` (s.submaps or s.queries) on `map` (globally, or near
// `predicted[i]` when given), in parallel; each result depends on its own inputs only.
std::vector<Candidate> MatchAll(const MapStacks& map, const Session& s, int session,
                                const std::vector<Submap>& list, const std::vector<int>& submaps,
                                const std::vector<Pose2>* predicted, const std::string& search,
                                const Options& o, Progress* progress, size_t* done) {
  std::vector<Candidate> out(submaps.size());
  const size_t base = *done;
  ParallelFor(
      submaps.size(), o.threads,
      [&](size_t i) {
        Candidate& c = out[i];
        const Submap& m = list[submaps[i]];
        c.session = session;
        c.submap = submaps[i];
        c.anchor = s.ids[m.anchor];
        c.first = s.ids[m.first];
        c.last = s.ids[m.last];
        c.session_from_anchor = s.poses[m.anchor];
        c.travel_m = s.travel_m[m.anchor];
        c.search = search;
        MatchSubmap(map, m, o, predicted == nullptr ? nullptr : &(*predicted)[i], &c);
      },
      [&](size_t finished) {
        if (progress != nullptr) progress->Update(base + finished);
      });
  if (progress != nullptr) *done += submaps.size();  // the progress counts global searches
  return out;
}

// Aligns session `index` on `map`: fills its result and its candidates' verdicts.
void AlignSession(const MapStacks& map, const Session& s, int index, const Options& o,
                  Progress* progress, size_t* done, SessionResult* r, std::vector<Candidate>* all) {
  std::vector<int> every(s.submaps.size());
  for (size_t i = 0; i < every.size(); ++i) every[i] = static_cast<int>(i);
  std::vector<Candidate> global =
      MatchAll(map, s, index, s.submaps, every, nullptr, "global", o, progress, done);
  sm::ConsensusOptions co;
  co.tolerance_m = o.consistency_m;
  co.tolerance_rad = o.consistency_rad;
  co.tolerance_per_m = o.consistency_per_m;
  co.tolerance_rad_per_m = o.consistency_rad_per_m;
  co.max_tolerance_m = o.max_consistency_m;
  co.max_tolerance_rad = o.max_consistency_rad;
  co.min_support = o.min_support;
  std::vector<sm::PlacementHypothesis> hypotheses;
  std::vector<int> owner;  // hypothesis -> global candidate
  for (size_t i = 0; i < global.size(); ++i) {
    if (global[i].found && global[i].reason.empty()) {
      hypotheses.push_back(HypothesisOf(global[i]));
      owner.push_back(static_cast<int>(i));
    }
  }
  for (size_t h = 0; h < hypotheses.size(); ++h) {
    const Pose2 x = hypotheses[h].MapFromSession();
    for (const auto& other : hypotheses) {
      const double travel = std::abs(other.travel_m - hypotheses[h].travel_m);
      global[owner[h]].support += sm::Agrees(x, other, travel, co);
    }
  }
  const sm::Consensus consensus = sm::FindConsensus(hypotheses, co);
  const int support = static_cast<int>(consensus.support.size());
  const int rival = static_cast<int>(consensus.rival.size());
  const std::string counts = std::to_string(hypotheses.size()) + " of " +
                             std::to_string(s.submaps.size()) + " submaps matched";
  r->support = support;
  if (support < o.min_support) {
    r->reason = "not aligned: the best transform is agreed by " + std::to_string(support) +
                " submap(s), " + std::to_string(o.min_support) + " needed (" + counts + ")";
  } else if (rival >= o.min_support && 2 * rival > support) {
    r->reason = "not aligned: ambiguous, a second transform is agreed by " + std::to_string(rival) +
                " other submaps against " + std::to_string(support) + " (" + counts + ")";
  } else {
    r->aligned = true;
  }
  std::vector<bool> in_support(global.size(), false);
  for (int h : consensus.support) in_support[owner[h]] = true;
  for (size_t h = 0; h < hypotheses.size(); ++h) {
    Candidate& c = global[owner[h]];
    if (!r->aligned) {
      c.reason = "rejected: the session is " + r->reason;
    } else if (in_support[owner[h]]) {
      c.accepted = true;
      c.reason =
          "accepted: one of " + std::to_string(support) + " submaps agreeing on the transform";
    } else {
      const Pose2 placed = consensus.fit.map_from_session * hypotheses[h].session_from_anchor;
      c.reason = "rejected: disagrees with the transform " + std::to_string(support) +
                 " submaps agree on (its anchor " +
                 Fixed((placed.translation() - c.map_from_anchor.translation()).norm(), 2) +
                 " m, " + Fixed(std::abs(NormalizeAngle(placed.yaw - c.map_from_anchor.yaw)), 3) +
                 " rad from where they put it)";
    }
  }
  std::vector<Candidate> local;
  if (r->aligned) {
    // Every other submap searched near where the agreed transform puts it.
    std::vector<int> rest;
    std::vector<Pose2> predicted;
    for (size_t i = 0; i < global.size(); ++i) {
      if (in_support[i]) continue;
      rest.push_back(static_cast<int>(i));
      predicted.push_back(consensus.fit.map_from_session * s.poses[s.submaps[i].anchor]);
    }
    local = MatchAll(map, s, index, s.submaps, rest, &predicted, "local", o, nullptr, done);
    std::vector<int> chosen = consensus.support;
    for (Candidate& c : local) {
      if (!c.found || !c.reason.empty()) continue;
      const sm::PlacementHypothesis h = HypothesisOf(c);
      if (sm::Agrees(consensus.fit.map_from_session, h,
                     sm::TravelFrom(hypotheses, consensus.support, h), co)) {
        c.accepted = true;
        c.reason = "accepted: found near the agreed place, and agrees with the transform";
        chosen.push_back(static_cast<int>(hypotheses.size()));
        hypotheses.push_back(h);
      } else {
        c.reason = "rejected: found near the agreed place but disagrees with the transform";
      }
    }
    const sm::TransformFit fit =
        sm::FitTransform(hypotheses, chosen, consensus.fit.map_from_session);
    // Keyframe queries near where the fitted transform puts them: more inter-session edges
    // (the submaps' anchors alone tie the sessions at a few places).
    std::vector<int> queries(s.queries.size());
    std::vector<Pose2> query_predicted;
    for (size_t q = 0; q < queries.size(); ++q) {
      queries[q] = static_cast<int>(q);
      query_predicted.push_back(fit.map_from_session * s.poses[s.queries[q].anchor]);
    }
    std::vector<Candidate> keyframes =
        MatchAll(map, s, index, s.queries, queries, &query_predicted, "keyframe", o, nullptr, done);
    for (Candidate& c : keyframes) {
      if (!c.found || !c.reason.empty()) continue;
      const sm::PlacementHypothesis h = HypothesisOf(c);
      if (sm::Agrees(fit.map_from_session, h, sm::TravelFrom(hypotheses, chosen, h), co)) {
        c.accepted = true;
        c.reason =
            "accepted: the keyframe found near the agreed place, and agrees with the "
            "transform";
      } else {
        c.reason =
            "rejected: the keyframe found near the agreed place but disagrees with the "
            "transform";
      }
    }
    local.insert(local.end(), keyframes.begin(), keyframes.end());
    r->map_from_session = fit.map_from_session;
    r->covariance = fit.covariance;
    r->support = static_cast<int>(chosen.size());
    r->reason = "aligned: " + std::to_string(support) +
                " submaps agree on the transform in the global search, " +
                std::to_string(chosen.size() - support) + " more near it (" + counts + ")";
  }
  if (progress != nullptr) progress->Update(*done);
  all->insert(all->end(), global.begin(), global.end());
  all->insert(all->end(), local.begin(), local.end());
}

// The likelihood field and stack of every aligned session's scans in the map frame.
MapStacks MapOf(const std::vector<Session>& sessions, const std::vector<SessionResult>& results,
                const Options& o, WorkerPool* pool) {
  std::vector<sm::Points> scans;
  for (size_t a = 0; a < results.size(); ++a) {
    if (!results[a].aligned) continue;
    const Session& s = sessions[a];
    for (size_t k = 0; k < s.ids.size(); ++k) {
      scans.push_back(sm::Transform(results[a].map_from_session * s.poses[k], s.points[k]));
    }
  }
  MapStacks stacks;
  const sm::LikelihoodField fine(scans, o.resolution_m, o.sigma_m, 1.0, o.max_gap_m, pool);
  stacks.fine = std::make_unique<sm::MultiResolutionField>(fine, o.branch_and_bound_depth);
  const sm::LikelihoodField coarse(scans, o.global_resolution_m, o.global_sigma_m, 1.0, o.max_gap_m,
                                   pool);
  stacks.coarse = std::make_unique<sm::MultiResolutionField>(coarse, o.branch_and_bound_depth);
  return stacks;
}

posegraph::Edge InterSessionEdge(const std::vector<MapNode>& map_nodes, int session,
                                 const Candidate& c) {
  // From the earlier map's keyframe nearest to the anchor's place (first of equals).
  size_t best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < map_nodes.size(); ++k) {
    const double d = (map_nodes[k].pose.translation() - c.map_from_anchor.translation()).norm();
    if (d < best_d) {
      best_d = d;
      best = k;
    }
  }
  posegraph::Edge e;
  e.from = map_nodes[best].joint_id;
  e.to = JointId(session, c.anchor);
  e.kind = posegraph::EdgeKind::kLoop;
  e.switchable = true;
  e.measurement2 = Between(map_nodes[best].pose, c.map_from_anchor);
  e.information2 = sm::InformationInFrame(c.information, c.map_from_anchor.yaw);
  return e;
}

}  // namespace

const cli::OptionTable<Options>& OptionTable() {
  // In the order of the manifest's "options" (and align.json's).
  static const cli::OptionTable<Options> table = {
      {"submap_nodes", "--submap-nodes", &Options::submap_nodes, "Keyframes per submap, at most"},
      {"submap_length_m", "--submap-length", &Options::submap_length_m,
       "Trajectory a submap spans, at most, m"},
      {"max_range_m", "--max-range", &Options::max_range_m, "Beams beyond are not used, m"},
      {"resolution_m", "--resolution", &Options::resolution_m, "Map likelihood field cell, m"},
      {"sigma_m", "--sigma", &Options::sigma_m, "Likelihood field kernel, m"},
      {"max_gap_m", "--max-gap", &Options::max_gap_m,
       "Consecutive beam points closer are joined in the field, m"},
      {"branch_and_bound_depth", "--depth", &Options::branch_and_bound_depth,
       "Branch-and-bound levels"},
      {"global_resolution_m", "--global-resolution", &Options::global_resolution_m,
       "Coarse likelihood field cell of the global search, m"},
      {"global_sigma_m", "--global-sigma", &Options::global_sigma_m,
       "Coarse likelihood field kernel, m"},
      {"global_voxel_m", "--global-voxel", &Options::global_voxel_m,
       "Submap thinning for the global search, m"},
      {"search_voxel_m", "--search-voxel", &Options::search_voxel_m,
       "Submap thinning for the searches on the fine field, m"},
      {"refine_voxel_m", "--refine-voxel", &Options::refine_voxel_m,
       "Submap thinning for the refinement, m"},
      {"angular_step_rad", "--angular-step", &Options::angular_step_rad,
       "Heading step of the search, rad (0: one cell at the farthest point)"},
      {"min_points", "--min-points", &Options::min_points,
       "Submaps with fewer points are not searched"},
      {"min_score", "--min-score", &Options::min_score, "Minimum match score"},
      {"min_hit_ratio", "--min-hit-ratio", &Options::min_hit_ratio,
       "Minimum fraction of points on surfaces"},
      {"degenerate_ratio", "--degenerate-ratio", &Options::degenerate_ratio,
       "Hessian eigenvalue ratio below which a match is degenerate (it does not vote)"},
      {"min_support", "--min-support", &Options::min_support,
       "Submaps that must agree on a transform (N)"},
      {"query_stride", "--query-stride", &Options::query_stride,
       "Once aligned, every n-th keyframe is searched near its place for more inter-session "
       "edges (0: none)"},
      {"consistency_m", "--consistency-m", &Options::consistency_m, "Agreement tolerance, m"},
      {"consistency_rad", "--consistency-rad", &Options::consistency_rad,
       "Agreement tolerance, rad"},
      {"consistency_per_m", "--consistency-per-m", &Options::consistency_per_m,
       "Agreement tolerance growth per metre of the session's trajectory, m/m"},
      {"consistency_rad_per_m", "--consistency-rad-per-m", &Options::consistency_rad_per_m,
       "Agreement tolerance growth per metre of the session's trajectory, rad/m"},
      {"max_consistency_m", "--max-consistency-m", &Options::max_consistency_m,
       "Agreement tolerance cap, m"},
      {"max_consistency_rad", "--max-consistency-rad", &Options::max_consistency_rad,
       "Agreement tolerance cap, rad"},
      {"local_window_m", "--local-window-m", &Options::local_window_m,
       "The other submaps are searched this near the agreed place, m"},
      {"local_window_rad", "--local-window-rad", &Options::local_window_rad,
       "...and within this of the agreed heading, rad"},
      {"information_scale", "--information-scale", &Options::information_scale,
       "Fit curvature to information"}};
  return table;
}

Result Run(const Options& o, const std::string& tool) {
  CheckOptions(o);
  std::vector<Session> sessions;
  for (const SessionInput& input : o.sessions) {
    sessions.push_back(ReadSession(input, o));
    BuildSubmaps(o, &sessions.back());
  }
  Result result;
  size_t total = 0;
  for (size_t i = 0; i < sessions.size(); ++i) {
    SessionResult r;
    r.index = static_cast<int>(i);
    r.log = sessions[i].input.log;
    r.graph = sessions[i].input.graph;
    r.nodes = static_cast<int>(sessions[i].ids.size());
    r.submaps = static_cast<int>(sessions[i].submaps.size());
    if (i > 0) total += sessions[i].submaps.size();
    result.sessions.push_back(r);
  }
  result.sessions[0].aligned = true;
  result.sessions[0].reason = "the map frame";
  posegraph::Graph joint;
  std::vector<MapNode> map_nodes;
  auto add_session = [&](int i) {
    const Session& s = sessions[i];
    const Pose2& x = result.sessions[i].map_from_session;
    for (posegraph::Node n : s.graph.nodes) {
      n.id = JointId(i, n.id);
      n.pose2 = x * n.pose2;
      joint.nodes.push_back(n);
    }
    for (posegraph::Edge e : s.graph.edges) {
      e.from = JointId(i, e.from);
      e.to = JointId(i, e.to);
      joint.edges.push_back(e);
    }
    for (size_t k = 0; k < s.ids.size(); ++k) {
      map_nodes.push_back({JointId(i, s.ids[k]), x * s.poses[k]});
    }
  };
  add_session(0);
  Progress progress(tool, "submaps", total);
  size_t done = 0;
  WorkerPool pool(o.threads);
  for (size_t i = 1; i < sessions.size(); ++i) {
    const MapStacks map = MapOf(sessions, result.sessions, o, &pool);
    SessionResult& r = result.sessions[i];
    const size_t first_candidate = result.candidates.size();
    AlignSession(map, sessions[i], static_cast<int>(i), o, &progress, &done, &r,
                 &result.candidates);
    if (!r.aligned) continue;
    std::vector<posegraph::Edge> edges;
    for (size_t c = first_candidate; c < result.candidates.size(); ++c) {
      if (result.candidates[c].accepted) {
        edges.push_back(InterSessionEdge(map_nodes, static_cast<int>(i), result.candidates[c]));
      }
    }
    r.inter_session_edges = static_cast<int>(edges.size());
    add_session(static_cast<int>(i));
    joint.edges.insert(joint.edges.end(), edges.begin(), edges.end());
  }
  progress.Finish();
  posegraph::Validate(joint, o.out / posegraph::kGraphFileName);

  EnsureWritableDirectory(o.out);
  Manifest manifest;
  manifest.tool = tool;
  for (const Session& s : sessions) {
    manifest.AddInput(o.out, s.log_manifest, "log");
    manifest.AddInput(o.out, s.graph_manifest, "graph");
  }
  WriteJsonFile(o.out / kAuditFileName, AuditJson(o, result, sessions, manifest.inputs));
  manifest.options = OptionTable().ToJson(o);
  manifest.AddFile(o.out, kAuditRole, kAuditFileName);
  Json aligned = Json::array();
  for (const SessionResult& r : result.sessions) aligned.push_back(r.aligned);
  manifest.extra["sessions"] = {{"count", result.sessions.size()}, {"aligned", aligned}};
  manifest.extra["node_ids"] = "session * 2^32 + local id (the scan index in the session's log)";
  manifest.frames = {{"nodes", "map_from_node (map = session 0's frame)"},
                     {"edges", "from_from_to"}};
  posegraph::WriteGraphFolder(o.out, joint, manifest);
  return result;
}

}  // namespace strata::align
