#pragma once
// Strata pose graph v1 (spec: formats/posegraph/README.md): nodes with SE(2) or SE(3) poses and
// relative-pose edges with information matrices, as written by match/loopclose (laser) and the
// RGB-D front end, read by optimize and eval.
//
// On disk, our own graph is a folder:
//   manifest.json   format "strata.posegraph", version 1 (common/manifest.h), files[role "graph"]
//   graph.pgr       binary file kind "PGRF", major 1 (common/binary.h): the whole graph, doubles
//                   bit-exact
// The same graph can be exchanged as g2o (VERTEX_SE2/EDGE_SE2, VERTEX_SE3:QUAT/EDGE_SE3:QUAT) or
// TORO 2D (VERTEX2/EDGE2) text. Those formats have no stamps, kinds or flags: the importers set
// kind = odometry for edges i -> i+1 and loop otherwise, and leave stamps unset.
//
// Conventions
//  - A node pose is map_from_node. An edge measurement is from_from_to (the pose of node `to` in
//    the frame of node `from`), the g2o convention.
//  - SE(2) information is over the g2o error (dx, dy, dyaw) of
//    measurement⁻¹ · (from⁻¹ · to), i.e. the translation error is in the measurement's frame.
//  - SE(3) information (6×6) is over the g2o error (dx, dy, dz, qx, qy, qz): translation first,
//    then the vector part of the unit quaternion measurement⁻¹ · (from⁻¹ · to) taken with w ≥ 0.
//    That is exactly g2o's EdgeSE3 χ² (note: the rotation part is half-angle, as in g2o).
//  - Information matrices are symmetric and their translation and rotation diagonal blocks are
//    positive definite (checked by every reader). The full matrix may be indefinite through its
//    cross terms: published benchmark files have such edges (cubicle.g2o), and SE-Sync's objective
//    only uses the blocks. The optimiser's χ² then drops the cross terms of that edge
//    (core/posegraph_solver documents it).
#include <cstdint>
#include <filesystem>
#include <istream>
#include <limits>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "common/manifest.h"
#include "types/pose2.h"

namespace strata::posegraph {

inline constexpr const char* kFormat = "strata.posegraph";  // manifest "format"
inline constexpr int kVersion = 1;                          // manifest "version"
inline constexpr const char* kBinaryKind = "PGRF";          // graph.pgr binary kind
inline constexpr uint8_t kBinaryMajor = 1;
inline constexpr uint16_t kBinaryMinor = 0;
inline constexpr const char* kGraphFileName = "graph.pgr";
inline constexpr const char* kGraphRole = "graph";

// Readers refuse larger declared counts before allocating.
inline constexpr uint64_t kMaxNodes = uint64_t{1} << 26;
inline constexpr uint64_t kMaxEdges = uint64_t{1} << 28;

enum class Dimension : uint8_t { kSE2 = 2, kSE3 = 3 };

enum class EdgeKind : uint8_t {
  kOdometry = 0,  // wheel odometry / sequential front-end increment
  kScan = 1,      // laser scan matching between nearby keyframes
  kVisual = 2,    // RGB-D / visual odometry between keyframes
  kLoop = 3,      // loop closure (may be false: robust back ends act on these)
};

using Matrix6d = Eigen::Matrix<double, 6, 6>;

struct Node {
  int64_t id = 0;               // unique within the graph; any int64 (need not be dense)
  std::optional<double> stamp;  // seconds in the log's time base; unset for g2o/TORO input
  Pose2 pose2;                  // map_from_node, SE(2) graphs
  Eigen::Isometry3d pose3 = Eigen::Isometry3d::Identity();  // map_from_node, SE(3) graphs
};

struct Edge {
  int64_t from = 0;
  int64_t to = 0;
  EdgeKind kind = EdgeKind::kOdometry;
  // True when the edge may be an outlier (a loop closure the front end is not sure of): robust
  // back ends (DCS, switchable constraints, GNC) may down-weight it. Importers set it for loops.
  bool switchable = false;
  Pose2 measurement2;                                              // from_from_to, SE(2) graphs
  Eigen::Isometry3d measurement3 = Eigen::Isometry3d::Identity();  // from_from_to, SE(3) graphs
  Eigen::Matrix3d information2 = Eigen::Matrix3d::Identity();      // over (x, y, yaw)
  Matrix6d information3 = Matrix6d::Identity();                    // over (x, y, z, qx, qy, qz)
};

struct Graph {
  Dimension dimension = Dimension::kSE2;
  std::vector<Node> nodes;  // in file order; ids unique
  std::vector<Edge> edges;  // in file order; endpoints refer to existing nodes, from != to
  bool is_se2() const { return dimension == Dimension::kSE2; }
  // Index of the node with `id` in `nodes`, or -1.
  int64_t IndexOf(int64_t id) const;
};

// The reader's test for an information matrix (3×3 or 6×6): finite, symmetric, translation and
// rotation diagonal blocks positive definite.
bool InformationIsUsable(const Eigen::MatrixXd& information);
// True when the whole matrix is positive definite (Cholesky succeeds).
bool InformationIsPositiveDefinite(const Eigen::MatrixXd& information);

// Checks the invariants above (unique ids, edges to existing nodes, from != to, finite values,
// symmetric positive-definite information, unit rotations). `source` names the file in errors.
void Validate(const Graph& graph, const std::filesystem::path& source);

// --- Our binary file (graph.pgr) -------------------------------------------------------------
std::vector<uint8_t> EncodeGraph(const Graph& graph);
Graph DecodeGraph(std::vector<uint8_t> bytes, const std::filesystem::path& name);
void WriteGraphFile(const std::filesystem::path& path, const Graph& graph);
Graph ReadGraphFile(const std::filesystem::path& path);

// --- The folder (manifest + graph.pgr) ---------------------------------------------------------
// Writes DIR/graph.pgr and then DIR/manifest.json (format kFormat, version kVersion) with the
// producer, inputs and options given in `manifest` (its format, version and files are filled
// in here; extra fields are kept and "dimension", "nodes", "edges" are added).
void WriteGraphFolder(const std::filesystem::path& dir, const Graph& graph, Manifest manifest);
// Reads a folder written by WriteGraphFolder (or its manifest.json path): checks the format and
// version, the graph file's SHA-256 against the manifest, and decodes it.
Graph ReadGraphFolder(const std::filesystem::path& dir_or_manifest);

// --- g2o ---------------------------------------------------------------------------------------
// Grammar and conventions are documented above the parser in g2o.cc. Files without VERTEX lines
// get their poses by chaining edge measurements over a spanning tree (breadth-first from the
// smallest id, odometry edges i -> i+1 preferred); nodes unreachable that way start at identity.
Graph ReadG2o(std::istream& in, const std::filesystem::path& name);
Graph ReadG2oFile(const std::filesystem::path& path);
// Writes a VERTEX line for every node then an EDGE line for every edge, with 17 significant
// digits (doubles round-trip exactly). Kinds, flags and stamps are not representable in g2o.
void WriteG2o(std::ostream& out, const Graph& graph);
void WriteG2oFile(const std::filesystem::path& path, const Graph& graph);

// --- TORO 2D -----------------------------------------------------------------------------------
// VERTEX2 id x y theta;  EDGE2 from to dx dy dtheta I_xx I_xy I_yy I_tt I_xt I_yt.
// (TORO's information order differs from g2o's I_xx I_xy I_xt I_yy I_yt I_tt.)
Graph ReadToro(std::istream& in, const std::filesystem::path& name);
Graph ReadToroFile(const std::filesystem::path& path);
void WriteToro(std::ostream& out, const Graph& graph);

// --- Any of the above by path --------------------------------------------------------------------
// A folder or manifest.json → ReadGraphFolder; *.pgr → ReadGraphFile; *.g2o → ReadG2oFile;
// *.graph / *.toro → ReadToroFile. Anything else is an Error naming the path.
Graph ReadAnyGraph(const std::filesystem::path& path);

// Spanning-tree initialisation used for files without VERTEX lines: sets every node's pose by
// chaining measurements from the node with the smallest id, through as few loop closures as
// possible (0-1 breadth-first search); the root of every connected component keeps its pose.
// Exposed for the optimiser's "tree" initialisation.
void InitializeBySpanningTree(Graph& graph);

}  // namespace strata::posegraph
