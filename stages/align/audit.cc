#include "stages/align/audit.h"

namespace strata::align {

namespace {

Json PoseJson(const Pose2& p) { return {{"x", p.x}, {"y", p.y}, {"yaw", p.yaw}}; }

Json MatrixJson(const Eigen::Matrix3d& m) {
  Json rows = Json::array();
  for (int r = 0; r < 3; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2)});
  return rows;
}

}  // namespace

Json OptionsJson(const Options& o) {
  return {{"submap_nodes", o.submap_nodes},
          {"submap_length_m", o.submap_length_m},
          {"max_range_m", o.max_range_m},
          {"resolution_m", o.resolution_m},
          {"sigma_m", o.sigma_m},
          {"max_gap_m", o.max_gap_m},
          {"branch_and_bound_depth", o.branch_and_bound_depth},
          {"global_resolution_m", o.global_resolution_m},
          {"global_sigma_m", o.global_sigma_m},
          {"global_voxel_m", o.global_voxel_m},
          {"search_voxel_m", o.search_voxel_m},
          {"refine_voxel_m", o.refine_voxel_m},
          {"angular_step_rad", o.angular_step_rad},
          {"min_points", o.min_points},
          {"min_score", o.min_score},
          {"min_hit_ratio", o.min_hit_ratio},
          {"degenerate_ratio", o.degenerate_ratio},
          {"min_support", o.min_support},
          {"query_stride", o.query_stride},
          {"consistency_m", o.consistency_m},
          {"consistency_rad", o.consistency_rad},
          {"consistency_per_m", o.consistency_per_m},
          {"consistency_rad_per_m", o.consistency_rad_per_m},
          {"max_consistency_m", o.max_consistency_m},
          {"max_consistency_rad", o.max_consistency_rad},
          {"local_window_m", o.local_window_m},
          {"local_window_rad", o.local_window_rad},
          {"information_scale", o.information_scale}};
}

Json AuditJson(const Options& o, const Result& result, const std::vector<Session>& sessions,
               const std::vector<ManifestFile>& inputs) {
  Json out = {{"format", kAuditFormat}, {"version", kAuditVersion}};
  out["map_frame"] = "session 0's frame";
  out["node_ids"] = "session * 2^32 + local id (the local id: the scan index in the session's log)";
  out["options"] = OptionsJson(o);
  Json list = Json::array();
  for (const SessionResult& r : result.sessions) {
    const ManifestFile& log = inputs[2 * r.index];
    const ManifestFile& graph = inputs[2 * r.index + 1];
    Json s = {{"index", r.index},
              {"log", log.path},
              {"log_sha256", log.sha256},
              {"graph", graph.path},
              {"graph_sha256", graph.sha256},
              {"nodes", r.nodes},
              {"submaps", r.submaps},
              {"aligned", r.aligned},
              {"reason", r.reason}};
    if (r.aligned) {
      s["map_from_session"] = PoseJson(r.map_from_session);
      s["covariance"] = MatrixJson(r.covariance);
      s["support"] = r.support;
      s["inter_session_edges"] = r.inter_session_edges;
    }
    list.push_back(std::move(s));
  }
  out["sessions"] = std::move(list);
  Json candidates = Json::array();
  for (const Candidate& c : result.candidates) {
    Json j = {{"session", c.session}, {"submap", c.submap}, {"anchor", c.anchor},
              {"first", c.first},     {"last", c.last},     {"search", c.search},
              {"found", c.found},     {"scored", c.scored}};
    if (c.found) {
      j["score"] = c.score;
      j["hit_ratio"] = c.hit_ratio;
      j["degenerate"] = c.degenerate;
      j["map_from_anchor"] = PoseJson(c.map_from_anchor);
      j["map_from_session"] = PoseJson(c.map_from_anchor * c.session_from_anchor.Inverse());
      if (c.search == "global") j["support"] = c.support;
    }
    j["accepted"] = c.accepted;
    j["reason"] = c.reason;
    candidates.push_back(std::move(j));
  }
  out["candidates"] = std::move(candidates);
  return out;
}

}  // namespace strata::align
