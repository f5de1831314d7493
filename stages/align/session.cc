#include "stages/align/session.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "common/error.h"
#include "common/manifest.h"
#include "core/scan_matching/log_geometry.h"
#include "formats/log/log.h"

namespace strata::align {
namespace fs = std::filesystem;
namespace sm = scan_matching;

Session ReadSession(const SessionInput& input, const Options& options) {
  Session s;
  s.input = input;
  const log::LogReader reader(input.log);
  s.log_manifest = reader.manifest_path();
  if (!reader.info().laser) {
    throw Error(s.log_manifest.string() +
                ": the log has no laser scans (strata-align matches laser submaps)");
  }
  s.graph_manifest = ManifestDir(input.graph) / "manifest.json";
  s.graph = posegraph::ReadGraphFolder(input.graph);
  if (!s.graph.is_se2()) {
    throw Error(s.graph_manifest.string() + ": an SE(3) graph; strata-align needs an SE(2) one");
  }
  if (s.graph.nodes.empty()) throw Error(s.graph_manifest.string() + ": the graph has no nodes");
  const std::vector<log::LaserScan> scans = reader.ReadScans();
  std::vector<const posegraph::Node*> nodes;
  for (const auto& n : s.graph.nodes) nodes.push_back(&n);
  std::sort(nodes.begin(), nodes.end(), [](auto* a, auto* b) { return a->id < b->id; });
  const sm::ScanGeometry geometry = sm::ScanGeometryOf(*reader.info().laser);
  for (const posegraph::Node* n : nodes) {
    const std::string where = s.graph_manifest.string() + ": node " + std::to_string(n->id);
    if (n->id < 0 || n->id >= kSessionIdStride) {
      throw Error(where + ": local ids must lie in [0, 2^32) (joint id = session * 2^32 + id)");
    }
    if (n->id >= static_cast<int64_t>(scans.size())) {
      throw Error(where + " is not a scan index of " + s.log_manifest.string() + " (" +
                  std::to_string(scans.size()) + " scans)");
    }
    if (n->stamp && std::abs(*n->stamp - scans[n->id].stamp) > 1e-6) {
      throw Error(where + " does not have the stamp of scan " + std::to_string(n->id) + " of " +
                  s.log_manifest.string() + ": the graph was not built from this log");
    }
    s.travel_m.push_back(s.poses.empty()
                             ? 0.0
                             : s.travel_m.back() +
                                   (n->pose2.translation() - s.poses.back().translation()).norm());
    s.ids.push_back(n->id);
    s.poses.push_back(n->pose2);
    s.points.push_back(sm::ScanToPoints(scans[n->id].ranges, geometry, options.max_range_m));
  }
  return s;
}

void BuildSubmaps(const Options& o, Session* session) {
  Session& s = *session;
  const size_t n = s.ids.size();
  const size_t per = static_cast<size_t>(std::max(2, o.submap_nodes));
  for (size_t first = 0; first < n;) {
    // At most `per` keyframes and submap_length_m of trajectory (at least two keyframes).
    size_t last = first;
    double length = 0.0;
    while (last + 1 < n && last + 1 - first < per) {
      const double step = (s.poses[last + 1].translation() - s.poses[last].translation()).norm();
      if (last > first && length + step > o.submap_length_m) break;
      length += step;
      ++last;
    }
    Submap m;
    m.first = first;
    m.last = last;
    m.anchor = first + (last - first) / 2;
    const Pose2 anchor_from_session = s.poses[m.anchor].Inverse();
    sm::Points all;
    for (size_t k = first; k <= last; ++k) {
      const sm::Points p = sm::Transform(anchor_from_session * s.poses[k], s.points[k]);
      all.insert(all.end(), p.begin(), p.end());
    }
    m.global_points = sm::VoxelFilter(all, o.global_voxel_m);
    m.search_points = sm::VoxelFilter(all, o.search_voxel_m);
    m.refine_points = sm::VoxelFilter(all, o.refine_voxel_m);
    s.submaps.push_back(std::move(m));
    first = last + 1;
  }
  for (size_t k = 0; o.query_stride > 0 && k < n; k += static_cast<size_t>(o.query_stride)) {
    Submap q;
    q.first = q.last = q.anchor = k;
    q.global_points = sm::VoxelFilter(s.points[k], o.global_voxel_m);
    q.search_points = sm::VoxelFilter(s.points[k], o.search_voxel_m);
    q.refine_points = sm::VoxelFilter(s.points[k], o.refine_voxel_m);
    s.queries.push_back(std::move(q));
  }
}

}  // namespace strata::align
