#include "stages/bundle/layers_view.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "formats/cloud/cloud.h"
#include "formats/posegraph/posegraph.h"

namespace strata::bundle {
namespace fs = std::filesystem;

namespace {

Eigen::Vector3d NodePosition(const posegraph::Graph& graph, const posegraph::Node& node) {
  if (graph.is_se2()) return {node.pose2.x, node.pose2.y, 0.0};
  return node.pose3.translation();
}

}  // namespace

int SessionOfTrajectory(const std::string& file) {
  const std::string prefix = "trajectory.session", suffix = ".tum";
  if (file.size() <= prefix.size() + suffix.size() || file.compare(0, prefix.size(), prefix) != 0 ||
      file.compare(file.size() - suffix.size(), suffix.size(), suffix) != 0) {
    return 0;
  }
  const std::string digits =
      file.substr(prefix.size(), file.size() - prefix.size() - suffix.size());
  if (digits.size() > 9 ||
      !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    return 0;
  }
  return std::stoi(digits);
}

LayersView LoadLayersView(const std::map<std::string, fs::path>& files) {
  LayersView view;
  auto find = [&](const char* name) -> const fs::path* {
    const auto it = files.find(name);
    return it == files.end() ? nullptr : &it->second;
  };
  if (const fs::path* p = find("grid.yaml")) view.grid = grid::ReadMap(*p);
  if (const fs::path* p = find("markers.json")) view.markers = markers::ReadMarkers(*p);
  if (const fs::path* p = find("trajectory.tum")) view.trajectory = trajectory::ReadTum(*p);
  for (const auto& [file, path] : files) {
    const int k = SessionOfTrajectory(file);
    if (k > 0) view.session_trajectories.emplace_back(k, trajectory::ReadTum(path));
  }
  std::sort(view.session_trajectories.begin(), view.session_trajectories.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  if (const fs::path* p = find("changes.json")) view.changes = changes::ReadChangesJson(*p);
  if (const fs::path* p = find("cloud.pcd")) {
    const cloud::Cloud c = cloud::ReadPcd(*p);
    view.points.reserve(c.points.size());
    for (const cloud::Point& q : c.points) {
      if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z)) continue;
      // The scene's labels: 0 ground, 1 obstacle, anything else unlabelled.
      const uint8_t label = q.label == cloud::kLabelGround     ? 0
                            : q.label == cloud::kLabelObstacle ? 1
                                                               : 2;
      view.points.push_back({Eigen::Vector3f(q.x, q.y, q.z), q.r, q.g, q.b, label});
    }
  }
  if (const fs::path* p = find("graph.g2o")) {
    // g2o carries no edge kinds; its importer marks every edge between non-consecutive ids as
    // a loop closure, which is what the pipeline's loop edges are.
    const posegraph::Graph graph = posegraph::ReadG2oFile(*p);
    for (const posegraph::Edge& edge : graph.edges) {
      if (edge.kind != posegraph::EdgeKind::kLoop) continue;
      view.loop_closures.emplace_back(NodePosition(graph, graph.nodes[graph.IndexOf(edge.from)]),
                                      NodePosition(graph, graph.nodes[graph.IndexOf(edge.to)]));
    }
  }
  return view;
}

}  // namespace strata::bundle
