#include "stages/bundle/layers_view.h"

#include "formats/posegraph/posegraph.h"

namespace strata::bundle {
namespace fs = std::filesystem;

namespace {

Eigen::Vector3d NodePosition(const posegraph::Graph& graph, const posegraph::Node& node) {
  if (graph.is_se2()) return {node.pose2.x, node.pose2.y, 0.0};
  return node.pose3.translation();
}

}  // namespace

LayersView LoadLayersView(const fs::path& dir) {
  LayersView view;
  if (fs::exists(dir / "grid.yaml")) view.grid = grid::ReadMap(dir / "grid.yaml");
  if (fs::exists(dir / "markers.json")) view.markers = markers::ReadMarkers(dir / "markers.json");
  if (fs::exists(dir / "trajectory.tum"))
    view.trajectory = trajectory::ReadTum(dir / "trajectory.tum");
  if (fs::exists(dir / "graph.g2o")) {
    // g2o carries no edge kinds; its importer marks every edge between non-consecutive ids as
    // a loop closure, which is what the pipeline's loop edges are.
    const posegraph::Graph graph = posegraph::ReadG2oFile(dir / "graph.g2o");
    for (const posegraph::Edge& edge : graph.edges) {
      if (edge.kind != posegraph::EdgeKind::kLoop) continue;
      view.loop_closures.emplace_back(NodePosition(graph, graph.nodes[graph.IndexOf(edge.from)]),
                                      NodePosition(graph, graph.nodes[graph.IndexOf(edge.to)]));
    }
  }
  return view;
}

}  // namespace strata::bundle
