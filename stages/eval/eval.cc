#include "stages/eval/eval.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>
#include <sstream>
#include <unordered_map>

#include <Eigen/Geometry>

#include "common/error.h"
#include "common/file_io.h"
#include "common/version.h"
#include "core/posegraph_solver/costs.h"

namespace strata::eval {
namespace fs = std::filesystem;
using trajectory::Trajectory;

namespace {

// Index of the pose nearest to `stamp` in a trajectory sorted by stamp, or -1 if none within
// max_dt.
int64_t Nearest(const Trajectory& t, double stamp, double max_dt) {
  const auto it =
      std::lower_bound(t.begin(), t.end(), stamp,
                       [](const trajectory::StampedPose& p, double s) { return p.stamp < s; });
  int64_t best = -1;
  double best_dt = max_dt;
  if (it != t.end() && it->stamp - stamp <= best_dt) {
    best = it - t.begin();
    best_dt = it->stamp - stamp;
  }
  if (it != t.begin()) {
    const double dt = stamp - (it - 1)->stamp;
    if (dt < best_dt || (best < 0 && dt <= best_dt)) best = (it - 1) - t.begin();
  }
  return best;
}

Trajectory Sorted(Trajectory t) {
  std::stable_sort(t.begin(), t.end(),
                   [](const auto& a, const auto& b) { return a.stamp < b.stamp; });
  return t;
}

}  // namespace

std::vector<Relation> ReadRelations(const fs::path& path) {
  const std::string text = ReadFileText(path);
  std::vector<Relation> relations;
  std::istringstream in(text);
  std::string line;
  int64_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream fields(line);
    std::vector<std::string> tokens;
    for (std::string t; fields >> t;) tokens.push_back(t);
    if (tokens.empty() || tokens[0][0] == '#') continue;
    if (tokens.size() != 8) {
      throw ErrorAtLine(
          path, number,
          "expected 8 fields (t1 t2 x y z roll pitch yaw), found " + std::to_string(tokens.size()));
    }
    double v[8];
    for (int k = 0; k < 8; ++k) {
      const std::string& t = tokens[k];
      const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v[k]);
      if (ec != std::errc() || end != t.data() + t.size() || !std::isfinite(v[k])) {
        throw ErrorAtLine(
            path, number,
            "field " + std::to_string(k + 1) + " is not a finite number: '" + t + "'");
      }
    }
    Relation r;
    r.t1 = v[0];
    r.t2 = v[1];
    r.motion.translation() = Eigen::Vector3d(v[2], v[3], v[4]);
    r.motion.linear() = (Eigen::AngleAxisd(v[7], Eigen::Vector3d::UnitZ()) *
                         Eigen::AngleAxisd(v[6], Eigen::Vector3d::UnitY()) *
                         Eigen::AngleAxisd(v[5], Eigen::Vector3d::UnitX()))
                            .toRotationMatrix();
    relations.push_back(r);
  }
  return relations;
}

RelationsResult ScoreRelations(const Trajectory& input, const std::vector<Relation>& relations,
                               const RelationsOptions& options) {
  Trajectory t = Sorted(input);
  for (auto& p : t) p.stamp += options.stamp_offset;
  RelationsResult result;
  result.relations = relations.size();
  std::vector<double> tr, tr2, ro, ro2, floor_t, floor_r, distinct_t, distinct_r;
  for (const Relation& r : relations) {
    const int64_t a = Nearest(t, r.t1, options.max_dt);
    const int64_t b = Nearest(t, r.t2, options.max_dt);
    if (a < 0 || b < 0) continue;
    const Eigen::Isometry3d estimated = t[a].pose.inverse() * t[b].pose;
    const Eigen::Isometry3d e = r.motion.inverse() * estimated;
    const double et = e.translation().norm();
    const double er = truth::RotationAngleDeg(e.linear());
    tr.push_back(et);
    tr2.push_back(et * et);
    ro.push_back(er);
    ro2.push_back(er * er);
    if (a == b) {
      ++result.same_pose;
      floor_t.push_back(r.motion.translation().norm());
      floor_r.push_back(truth::RotationAngleDeg(r.motion.linear()));
    } else {
      floor_t.push_back(0.0);
      floor_r.push_back(0.0);
      distinct_t.push_back(et);
      distinct_r.push_back(er);
    }
  }
  result.matched = tr.size();
  result.translation_m = Stats(std::move(tr));
  result.translation2_m2 = Stats(std::move(tr2));
  result.rotation_deg = Stats(std::move(ro));
  result.rotation2_deg2 = Stats(std::move(ro2));
  result.floor_translation_m = Stats(std::move(floor_t));
  result.floor_rotation_deg = Stats(std::move(floor_r));
  result.distinct_translation_m = Stats(std::move(distinct_t));
  result.distinct_rotation_deg = Stats(std::move(distinct_r));
  return result;
}

GraphScore ScoreGraph(const posegraph::Graph& graph, const posegraph::Graph* solution,
                      const fs::path& solution_name) {
  GraphScore score;
  score.nodes = graph.nodes.size();
  score.edges = graph.edges.size();
  if (solution == nullptr) {
    score.chi2 = posegraph_solver::Chi2(graph);
    score.sesync = posegraph_solver::SeSyncObjective(graph);
    return score;
  }
  if (solution->dimension != graph.dimension)
    throw ErrorInFile(solution_name, "solution dimension differs from the graph's");
  std::unordered_map<int64_t, size_t> index;
  for (size_t i = 0; i < solution->nodes.size(); ++i) index.emplace(solution->nodes[i].id, i);
  posegraph::Graph posed = graph;
  for (posegraph::Node& n : posed.nodes) {
    const auto it = index.find(n.id);
    if (it == index.end())
      throw ErrorInFile(solution_name, "has no pose for node " + std::to_string(n.id));
    n.pose2 = solution->nodes[it->second].pose2;
    n.pose3 = solution->nodes[it->second].pose3;
  }
  score.chi2 = posegraph_solver::Chi2(posed);
  score.sesync = posegraph_solver::SeSyncObjective(posed);
  return score;
}

namespace {
// 0 free, 1 occupied, -1 unknown.
int CellState(int8_t v) {
  if (v < 0) return -1;
  if (v <= grid::kSaveFreeCell) return 0;
  if (v >= grid::kSaveOccupiedCell) return 1;
  return -1;
}

// The cell of `to` under the centre of `from`'s cell (x, y), possibly outside `to`.
Eigen::Vector2i CellUnder(const grid::OccupancyGrid& from, const grid::OccupancyGrid& to, int x,
                          int y, const Eigen::Isometry2d& to_from_from) {
  const Eigen::Vector2d centre =
      to_from_from * (from.origin_m + from.resolution_m * Eigen::Vector2d(x + 0.5, y + 0.5));
  const Eigen::Vector2d cell = (centre - to.origin_m) / to.resolution_m;
  return {static_cast<int>(std::floor(cell.x())), static_cast<int>(std::floor(cell.y()))};
}

int StateAt(const grid::OccupancyGrid& g, int x, int y) {
  if (x < 0 || y < 0 || x >= g.width || y >= g.height) return -1;
  return CellState(g.at(x, y));
}

bool OccupiedNear(const grid::OccupancyGrid& g, const Eigen::Vector2i& c, int tolerance) {
  for (int dy = -tolerance; dy <= tolerance; ++dy) {
    for (int dx = -tolerance; dx <= tolerance; ++dx) {
      if (StateAt(g, c.x() + dx, c.y() + dy) == 1) return true;
    }
  }
  return false;
}

}  // namespace

GridAgreement CompareGrids(const grid::OccupancyGrid& a, const grid::OccupancyGrid& b,
                           int tolerance_cells, const Eigen::Isometry2d& a_from_b) {
  const Eigen::Isometry2d b_from_a = a_from_b.inverse();
  GridAgreement r;
  r.tolerance_cells = std::max(0, tolerance_cells);
  size_t a_hit = 0, b_hit = 0;
  for (int y = 0; y < a.height; ++y) {
    for (int x = 0; x < a.width; ++x) {
      const int sa = CellState(a.at(x, y));
      if (sa < 0) continue;
      ++r.known_a;
      const Eigen::Vector2i cb = CellUnder(a, b, x, y, b_from_a);
      if (sa == 1) {
        ++r.occupied_a;
        if (OccupiedNear(b, cb, r.tolerance_cells)) ++a_hit;
      }
      const int sb = StateAt(b, cb.x(), cb.y());
      if (sb < 0) continue;
      ++r.known_both;
      if (sa == sb) ++r.agree;
      if (sa == 1 && sb == 1) ++r.occupied_both;
      if (sa == 1 || sb == 1) ++r.occupied_either;
    }
  }
  for (int y = 0; y < b.height; ++y) {
    for (int x = 0; x < b.width; ++x) {
      if (CellState(b.at(x, y)) != 1) continue;
      ++r.occupied_b;
      if (OccupiedNear(a, CellUnder(b, a, x, y, a_from_b), r.tolerance_cells)) ++b_hit;
    }
  }
  r.agreement = r.known_both ? static_cast<double>(r.agree) / r.known_both : 0.0;
  r.occupied_iou =
      r.occupied_either ? static_cast<double>(r.occupied_both) / r.occupied_either : 0.0;
  r.occupied_recall = r.occupied_b ? static_cast<double>(b_hit) / r.occupied_b : 0.0;
  r.occupied_precision = r.occupied_a ? static_cast<double>(a_hit) / r.occupied_a : 0.0;
  return r;
}

MarkerErrors CompareMarkers(const markers::MarkerSet& estimate,
                            const markers::MarkerSet& reference) {
  MarkerErrors r;
  r.estimate = estimate.markers.size();
  r.reference = reference.markers.size();
  std::vector<double> errors;
  for (const markers::Marker& ref : reference.markers) {
    const auto it = std::find_if(estimate.markers.begin(), estimate.markers.end(),
                                 [&](const markers::Marker& m) { return m.name == ref.name; });
    if (it == estimate.markers.end()) {
      r.missing.push_back(ref.name);
      continue;
    }
    errors.push_back((it->position - ref.position).norm());
  }
  r.position_m = Stats(std::move(errors));
  return r;
}

Json ToJson(const GridAgreement& r) {
  return {{"format", kMetricsFormat},
          {"version", kMetricsVersion},
          {"metric", "grid"},
          {"known_both", r.known_both},
          {"agree", r.agree},
          {"agreement", r.agreement},
          {"occupied_both", r.occupied_both},
          {"occupied_either", r.occupied_either},
          {"occupied_iou", r.occupied_iou},
          {"tolerance_cells", r.tolerance_cells},
          {"occupied_a", r.occupied_a},
          {"occupied_b", r.occupied_b},
          {"occupied_recall", r.occupied_recall},
          {"occupied_precision", r.occupied_precision}};
}

Json ToJson(const MarkerErrors& r) {
  return {{"format", kMetricsFormat},
          {"version", kMetricsVersion},
          {"metric", "markers"},
          {"estimate", r.estimate},
          {"reference", r.reference},
          {"missing", r.missing},
          {"position_m", ToJson(r.position_m)}};
}

Json ToJson(const ErrorStats& s) {
  return {{"count", s.count}, {"rmse", s.rmse}, {"mean", s.mean}, {"median", s.median},
          {"std", s.std},     {"min", s.min},   {"max", s.max}};
}

Json ToJson(const AteResult& r) {
  return {{"format", kMetricsFormat},
          {"version", kMetricsVersion},
          {"metric", "ate"},
          {"estimate_poses", r.estimate_poses},
          {"reference_poses", r.reference_poses},
          {"matched", r.translation_m.count},
          {"scale", r.scale},
          {"translation_m", ToJson(r.translation_m)}};
}

Json ToJson(const RpeResult& r) {
  return {{"format", kMetricsFormat},
          {"version", kMetricsVersion},
          {"metric", "rpe"},
          {"pairs", r.translation_m.count},
          {"translation_m", ToJson(r.translation_m)},
          {"rotation_deg", ToJson(r.rotation_deg)}};
}

Json ToJson(const RelationsResult& r) {
  return {{"format", kMetricsFormat},
          {"version", kMetricsVersion},
          {"metric", "relations"},
          {"relations", r.relations},
          {"matched", r.matched},
          {"translation_m", ToJson(r.translation_m)},
          {"translation2_m2", ToJson(r.translation2_m2)},
          {"rotation_deg", ToJson(r.rotation_deg)},
          {"rotation2_deg2", ToJson(r.rotation2_deg2)},
          {"floor",
           {{"comment",
             "score of an exact trajectory at the same poses: relations with both ends at one "
             "pose keep their whole motion as error"},
            {"same_pose", r.same_pose},
            {"translation_m", ToJson(r.floor_translation_m)},
            {"rotation_deg", ToJson(r.floor_rotation_deg)}}},
          {"distinct_ends",
           {{"relations", r.matched - r.same_pose},
            {"translation_m", ToJson(r.distinct_translation_m)},
            {"rotation_deg", ToJson(r.distinct_rotation_deg)}}}};
}

Json ToJson(const GraphScore& r) {
  return {{"format", kMetricsFormat}, {"version", kMetricsVersion}, {"metric", "graph"},
          {"nodes", r.nodes},         {"edges", r.edges},           {"chi2", r.chi2},
          {"sesync", r.sesync}};
}

void WriteMetrics(const fs::path& dir, const Json& metrics, const std::vector<fs::path>& inputs,
                  const Json& options) {
  EnsureWritableDirectory(dir);
  fs::remove(dir / "manifest.json");
  WriteJsonFile(dir / "metrics.json", metrics);
  Manifest m;
  m.format = kMetricsFormat;
  m.version = kMetricsVersion;
  m.tool = "strata-eval";
  m.tool_version = ::strata::kVersion;
  for (const fs::path& p : inputs)
    m.AddInput(dir, fs::is_directory(p) ? p / "manifest.json" : p, "input");
  m.options = options;
  m.AddFile(dir, "metrics", "metrics.json");
  WriteManifest(dir, m);
}

}  // namespace strata::eval
