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

Json AuditJson(const Options& o, const Result& result, const std::vector<Session>& sessions,
               const std::vector<ManifestFile>& inputs) {
  Json out = {{"format", kAuditFormat}, {"version", kAuditVersion}};
  out["map_frame"] = "session 0's frame";
  out["node_ids"] = "session * 2^32 + local id (the local id: the scan index in the session's log)";
  out["options"] = OptionTable().ToJson(o);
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
