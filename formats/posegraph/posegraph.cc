#include "formats/posegraph/posegraph.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <unordered_map>

#include "common/binary.h"
#include "common/error.h"
#include "common/file_io.h"
#include "common/version.h"

namespace strata::posegraph {
namespace fs = std::filesystem;

int64_t Graph::IndexOf(int64_t id) const {
  for (size_t i = 0; i < nodes.size(); ++i) {
    if (nodes[i].id == id) return static_cast<int64_t>(i);
  }
  return -1;
}

namespace {

template <typename M>
bool IsFinite(const M& m) {
  return m.allFinite();
}

bool IsPositiveDefinite(const Eigen::MatrixXd& m) {
  Eigen::LLT<Eigen::MatrixXd> llt(m);
  return llt.info() == Eigen::Success;
}

bool IsRotation(const Eigen::Matrix3d& r) {
  return r.allFinite() &&
         (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-9 &&
         std::abs(r.determinant() - 1.0) < 1e-9;
}

}  // namespace

bool InformationIsUsable(const Eigen::MatrixXd& information) {
  const Eigen::Index n = information.rows();
  if (n != information.cols() || (n != 3 && n != 6) || !information.allFinite()) return false;
  const double scale = information.cwiseAbs().maxCoeff();
  if (!((information - information.transpose()).cwiseAbs().maxCoeff() <= 1e-9 * scale))
    return false;
  const Eigen::Index t = n == 3 ? 2 : 3;
  return IsPositiveDefinite(information.topLeftCorner(t, t)) &&
         IsPositiveDefinite(information.bottomRightCorner(n - t, n - t));
}

bool InformationIsPositiveDefinite(const Eigen::MatrixXd& information) {
  return IsPositiveDefinite(information);
}

void Validate(const Graph& graph, const fs::path& source) {
  std::unordered_map<int64_t, size_t> index;
  index.reserve(graph.nodes.size());
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    const Node& n = graph.nodes[i];
    if (!index.emplace(n.id, i).second) {
      throw ErrorInFile(source,
                        "node " + std::to_string(i) + ": duplicated id " + std::to_string(n.id));
    }
    const bool finite =
        graph.is_se2()
            ? std::isfinite(n.pose2.x) && std::isfinite(n.pose2.y) && std::isfinite(n.pose2.yaw)
            : IsRotation(n.pose3.linear()) && n.pose3.translation().allFinite();
    if (!finite)
      throw ErrorInFile(source,
                        "node id " + std::to_string(n.id) + ": pose not finite or not a rotation");
    if (n.stamp && !std::isfinite(*n.stamp)) {
      throw ErrorInFile(source, "node id " + std::to_string(n.id) + ": stamp not finite");
    }
  }
  for (size_t i = 0; i < graph.edges.size(); ++i) {
    const Edge& e = graph.edges[i];
    const std::string what = "edge " + std::to_string(i) + " (" + std::to_string(e.from) + " -> " +
                             std::to_string(e.to) + "): ";
    if (!index.count(e.from) || !index.count(e.to))
      throw ErrorInFile(source, what + "refers to a missing node");
    if (e.from == e.to) throw ErrorInFile(source, what + "connects a node to itself");
    if (graph.is_se2()) {
      if (!std::isfinite(e.measurement2.x) || !std::isfinite(e.measurement2.y) ||
          !std::isfinite(e.measurement2.yaw)) {
        throw ErrorInFile(source, what + "measurement not finite");
      }
      if (!InformationIsUsable(e.information2)) {
        throw ErrorInFile(source,
                          what + "information is not symmetric with positive-definite blocks");
      }
    } else {
      if (!IsRotation(e.measurement3.linear()) || !e.measurement3.translation().allFinite()) {
        throw ErrorInFile(source, what + "measurement not finite or not a rotation");
      }
      if (!InformationIsUsable(e.information3)) {
        throw ErrorInFile(source,
                          what + "information is not symmetric with positive-definite blocks");
      }
    }
  }
}

// --- Binary --------------------------------------------------------------------------------------
//
// Payload of graph.pgr (little endian, minor 0):
//   u8  dimension (2 or 3)
//   u64 node count N, then N times:
//       i64 id; u8 has_stamp; f64 stamp (0 when absent);
//       SE(2): f64 x, y, yaw      SE(3): f64 tx, ty, tz, then the rotation matrix row-major (9)
//   u64 edge count M, then M times:
//       i64 from; i64 to; u8 kind; u8 flags (bit 0: switchable);
//       measurement as for nodes;
//       information upper triangle row by row (SE(2): 6 doubles, SE(3): 21 doubles)

namespace {

void PutPose2(ByteWriter& w, const Pose2& p) {
  w.F64(p.x);
  w.F64(p.y);
  w.F64(p.yaw);
}

void PutPose3(ByteWriter& w, const Eigen::Isometry3d& p) {
  for (int r = 0; r < 3; ++r) w.F64(p.translation()(r));
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) w.F64(p.linear()(r, c));
  }
}

template <typename M>
void PutUpper(ByteWriter& w, const M& m) {
  for (int r = 0; r < m.rows(); ++r) {
    for (int c = r; c < m.cols(); ++c) w.F64(m(r, c));
  }
}

Pose2 GetPose2(ByteReader& r) {
  Pose2 p;
  p.x = r.FiniteF64("pose x");
  p.y = r.FiniteF64("pose y");
  p.yaw = r.FiniteF64("pose yaw");
  return p;
}

Eigen::Isometry3d GetPose3(ByteReader& r) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  for (int k = 0; k < 3; ++k) p.translation()(k) = r.FiniteF64("pose translation");
  const uint64_t at = r.offset();
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m(i, j) = r.FiniteF64("pose rotation entry");
  }
  if (!IsRotation(m))
    throw ErrorAtOffset(r.file(), at, "rotation matrix is not orthonormal with determinant 1");
  p.linear() = m;
  return p;
}

template <typename M>
M GetUpper(ByteReader& r) {
  M m;
  for (int i = 0; i < m.rows(); ++i) {
    for (int j = i; j < m.cols(); ++j) m(i, j) = m(j, i) = r.FiniteF64("information entry");
  }
  return m;
}

}  // namespace

std::vector<uint8_t> EncodeGraph(const Graph& graph) {
  ByteWriter w;
  w.U8(static_cast<uint8_t>(graph.dimension));
  w.U64(graph.nodes.size());
  for (const Node& n : graph.nodes) {
    w.I64(n.id);
    w.U8(n.stamp ? 1 : 0);
    w.F64(n.stamp.value_or(0.0));
    if (graph.is_se2()) {
      PutPose2(w, n.pose2);
    } else {
      PutPose3(w, n.pose3);
    }
  }
  w.U64(graph.edges.size());
  for (const Edge& e : graph.edges) {
    w.I64(e.from);
    w.I64(e.to);
    w.U8(static_cast<uint8_t>(e.kind));
    w.U8(e.switchable ? 1 : 0);
    if (graph.is_se2()) {
      PutPose2(w, e.measurement2);
      PutUpper(w, e.information2);
    } else {
      PutPose3(w, e.measurement3);
      PutUpper(w, e.information3);
    }
  }
  BinaryHeader header;
  header.major = kBinaryMajor;
  header.kind = kBinaryKind;
  header.minor = kBinaryMinor;
  return EncodeBinaryFile(header, w.bytes());
}

Graph DecodeGraph(std::vector<uint8_t> bytes, const fs::path& name) {
  const BinaryFile file = DecodeBinaryFile(std::move(bytes), name, kBinaryKind, kBinaryMajor);
  ByteReader r = file.Payload();
  Graph graph;
  const uint64_t dim_at = r.offset();
  const uint8_t dim = r.U8("dimension");
  if (dim != 2 && dim != 3) {
    throw ErrorAtOffset(name, dim_at, "dimension must be 2 or 3, got " + std::to_string(dim));
  }
  graph.dimension = static_cast<Dimension>(dim);
  const bool se2 = graph.is_se2();
  const uint64_t node_bytes = 8 + 1 + 8 + (se2 ? 3 : 12) * 8;
  const uint64_t node_count_at = r.offset();
  const uint64_t node_count = r.Count("node count", node_bytes);
  if (node_count > kMaxNodes)
    throw ErrorAtOffset(name, node_count_at, "node count exceeds the limit");
  graph.nodes.resize(node_count);
  for (Node& n : graph.nodes) {
    n.id = r.I64("node id");
    const uint64_t flag_at = r.offset();
    const uint8_t has_stamp = r.U8("stamp flag");
    if (has_stamp > 1) throw ErrorAtOffset(name, flag_at, "stamp flag must be 0 or 1");
    const double stamp = r.FiniteF64("stamp");
    if (has_stamp) n.stamp = stamp;
    if (se2) {
      n.pose2 = GetPose2(r);
    } else {
      n.pose3 = GetPose3(r);
    }
  }
  const uint64_t edge_bytes = 8 + 8 + 1 + 1 + (se2 ? 3 + 6 : 12 + 21) * 8;
  const uint64_t edge_count_at = r.offset();
  const uint64_t edge_count = r.Count("edge count", edge_bytes);
  if (edge_count > kMaxEdges)
    throw ErrorAtOffset(name, edge_count_at, "edge count exceeds the limit");
  graph.edges.resize(edge_count);
  for (Edge& e : graph.edges) {
    e.from = r.I64("edge from");
    e.to = r.I64("edge to");
    const uint64_t kind_at = r.offset();
    const uint8_t kind = r.U8("edge kind");
    if (kind > static_cast<uint8_t>(EdgeKind::kLoop)) {
      throw ErrorAtOffset(name, kind_at, "unknown edge kind " + std::to_string(kind));
    }
    e.kind = static_cast<EdgeKind>(kind);
    const uint8_t flags = r.U8("edge flags");
    if (flags > 1)
      throw ErrorAtOffset(name, kind_at + 1, "unknown edge flags " + std::to_string(flags));
    e.switchable = (flags & 1) != 0;
    if (se2) {
      e.measurement2 = GetPose2(r);
      e.information2 = GetUpper<Eigen::Matrix3d>(r);
    } else {
      e.measurement3 = GetPose3(r);
      e.information3 = GetUpper<Matrix6d>(r);
    }
  }
  // Minor versions only append: bytes after what minor 0 defines are skipped.
  Validate(graph, name);
  return graph;
}

void WriteGraphFile(const fs::path& path, const Graph& graph) {
  const std::vector<uint8_t> bytes = EncodeGraph(graph);
  WriteFileAtomic(path,
                  std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

Graph ReadGraphFile(const fs::path& path) { return DecodeGraph(ReadFileBytes(path), path); }

// --- Folder --------------------------------------------------------------------------------------

void WriteGraphFolder(const fs::path& dir, const Graph& graph, Manifest manifest) {
  EnsureWritableDirectory(dir);
  WriteGraphFile(dir / kGraphFileName, graph);
  manifest.format = kFormat;
  manifest.version = kVersion;
  if (manifest.tool_version.empty()) manifest.tool_version = ::strata::kVersion;
  if (manifest.units.empty()) manifest.units = {{"length", "m"}, {"angle", "rad"}, {"time", "s"}};
  if (manifest.frames.empty())
    manifest.frames = {{"nodes", "map_from_node"}, {"edges", "from_from_to"}};
  manifest.files.erase(std::remove_if(manifest.files.begin(), manifest.files.end(),
                                      [](const ManifestFile& f) { return f.role == kGraphRole; }),
                       manifest.files.end());
  manifest.AddFile(dir, kGraphRole, kGraphFileName);
  manifest.extra["dimension"] = graph.is_se2() ? 2 : 3;
  manifest.extra["nodes"] = graph.nodes.size();
  manifest.extra["edges"] = graph.edges.size();
  WriteManifest(dir, manifest);
}

Graph ReadGraphFolder(const fs::path& dir_or_manifest) {
  const fs::path dir = ManifestDir(dir_or_manifest);
  const fs::path manifest_path = dir / "manifest.json";
  const Manifest manifest = ReadManifest(manifest_path, kFormat, {kVersion});
  const ManifestFile& file = manifest.File(kGraphRole, manifest_path);
  const fs::path path = ResolveInside(dir, file.path, manifest_path);
  std::vector<uint8_t> bytes = ReadFileBytes(path);
  const std::string sha =
      Sha256Hex(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  if (sha != file.sha256) {
    throw ErrorInFile(manifest_path,
                      "SHA-256 of " + file.path + " does not match the manifest (file changed?)");
  }
  return DecodeGraph(std::move(bytes), path);
}

// --- Any -----------------------------------------------------------------------------------------

Graph ReadAnyGraph(const fs::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec) || path.filename() == "manifest.json")
    return ReadGraphFolder(path);
  const std::string ext = path.extension().string();
  if (ext == ".pgr") return ReadGraphFile(path);
  if (ext == ".g2o") return ReadG2oFile(path);
  if (ext == ".graph" || ext == ".toro") return ReadToroFile(path);
  throw ErrorInFile(path,
                    "unknown pose-graph file type (expected a strata.posegraph folder, .pgr, .g2o, "
                    ".graph or .toro)");
}

// --- Spanning tree -------------------------------------------------------------------------------

void InitializeBySpanningTree(Graph& graph) {
  if (graph.nodes.empty()) return;
  std::unordered_map<int64_t, size_t> index;
  for (size_t i = 0; i < graph.nodes.size(); ++i) index.emplace(graph.nodes[i].id, i);
  std::vector<std::vector<size_t>> adjacent(graph.nodes.size());
  for (size_t k = 0; k < graph.edges.size(); ++k) {
    adjacent[index.at(graph.edges[k].from)].push_back(k);
    adjacent[index.at(graph.edges[k].to)].push_back(k);
  }
  // 0-1 breadth-first search: an odometry-like edge costs 0, a loop closure 1, so every node is
  // reached through as few loop closures as possible; a node's pose is set when it is settled.
  struct Step {
    size_t node;
    int64_t edge;  // -1 for a root
  };
  std::vector<bool> settled(graph.nodes.size(), false);
  std::vector<size_t> order(graph.nodes.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](size_t a, size_t b) { return graph.nodes[a].id < graph.nodes[b].id; });
  for (size_t root : order) {
    if (settled[root]) continue;
    std::deque<Step> queue{{root, -1}};
    while (!queue.empty()) {
      const Step step = queue.front();
      queue.pop_front();
      if (settled[step.node]) continue;
      settled[step.node] = true;
      Node& n = graph.nodes[step.node];
      if (step.edge >= 0) {
        const Edge& e = graph.edges[step.edge];
        const bool forward = index.at(e.to) == step.node;
        const Node& from = graph.nodes[index.at(forward ? e.from : e.to)];
        if (graph.is_se2()) {
          n.pose2 = forward ? from.pose2 * e.measurement2 : from.pose2 * e.measurement2.Inverse();
        } else {
          n.pose3 = forward ? from.pose3 * e.measurement3 : from.pose3 * e.measurement3.inverse();
        }
      }
      for (size_t k : adjacent[step.node]) {
        const Edge& e = graph.edges[k];
        const size_t a = index.at(e.from), b = index.at(e.to);
        const size_t next = (a == step.node) ? b : a;
        if (settled[next]) continue;
        if (e.kind == EdgeKind::kLoop) {
          queue.push_back({next, static_cast<int64_t>(k)});
        } else {
          queue.push_front({next, static_cast<int64_t>(k)});
        }
      }
    }
  }
}

}  // namespace strata::posegraph
