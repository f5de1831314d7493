#include "stages/bundle/layers_view.h"

#include <cmath>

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

LayersView LoadLayersView(const std::map<std::string, fs::path>& files) {
  LayersView view;
  auto find = [&](const char* name) -> const fs::path* {
    const auto it = files.find(name);
    return it == files.end() ? nullptr : &it->second;
  };
  if (const fs::path* p = find("grid.yaml")) view.grid = grid::ReadMap(*p);
  if (const fs::path* p = find("markers.json")) view.markers = markers::ReadMarkers(*p);
  if (const fs::path* p = find("trajectory.tum")) view.trajectory = trajectory::ReadTum(*p);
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
