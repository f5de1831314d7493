#include "stages/loopclose/submaps.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "common/error.h"
#include "core/scan_matching/log_geometry.h"

namespace strata::loopclose {
namespace sm = scan_matching;

Keyframes KeyframesOf(const posegraph::Graph& graph, const log::LaserCalibration& laser,
                      const std::vector<log::LaserScan>& scans, const LaserOptions& o) {
  Keyframes result;
  std::vector<const posegraph::Node*>& nodes = result.nodes;  // in scan order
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
  const sm::ScanGeometry geometry = sm::ScanGeometryOf(laser);

  std::vector<sm::Points> points(n);
  std::vector<double> s(n, 0.0);  // trajectory length from the first node
  for (size_t k = 0; k < n; ++k) {
    points[k] = sm::ScanToPoints(scans[nodes[k]->id].ranges, geometry, o.max_range_m);
    if (k > 0) {
      s[k] = s[k - 1] + (nodes[k]->pose2.translation() - nodes[k - 1]->pose2.translation()).norm();
    }
  }
  result.points = std::move(points);
  result.s = std::move(s);
  return result;
}

std::vector<Submap> BuildSubmaps(const Keyframes& keyframes, const LaserOptions& o) {
  const std::vector<const posegraph::Node*>& nodes = keyframes.nodes;
  const std::vector<double>& s = keyframes.s;
  const size_t n = nodes.size();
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
  return submaps;
}

std::unique_ptr<sm::MultiResolutionField> BuildStack(const Keyframes& keyframes, const Submap& m,
                                                     const LaserOptions& o) {
  const std::vector<const posegraph::Node*>& nodes = keyframes.nodes;
  const std::vector<sm::Points>& points = keyframes.points;
  const Pose2 anchor_pose = nodes[m.anchor]->pose2;
  std::vector<sm::Points> scans_anchor;
  for (size_t k : m.nodes) {
    scans_anchor.push_back(sm::Transform(Between(anchor_pose, nodes[k]->pose2), points[k]));
  }
  const sm::LikelihoodField field(scans_anchor, o.resolution_m, o.sigma_m, 1.0, o.max_gap_m);
  return std::make_unique<sm::MultiResolutionField>(field, o.branch_and_bound_depth);
}

}  // namespace strata::loopclose
