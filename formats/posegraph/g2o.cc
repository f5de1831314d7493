// g2o and TORO 2D text pose graphs.
//
// g2o grammar accepted here (one record per line, fields separated by spaces or tabs):
//
//   line     := blank | comment | record
//   comment  := '#' anything
//   record   := VERTEX_SE2 id x y theta
//             | EDGE_SE2 from to dx dy dtheta I11 I12 I13 I22 I23 I33
//             | VERTEX_SE3:QUAT id x y z qx qy qz qw
//             | EDGE_SE3:QUAT from to dx dy dz qx qy qz qw I11 I12 .. I16 I22 .. I26 .. I66
//             | FIX id...                      (accepted and ignored: we fix the first node)
//   id       := a base-10 int64;  every number := a finite decimal double
//
//  - The information matrix is given as its upper triangle row by row (6 numbers in 2D, 21 in
//    3D); in 3D the order is (x, y, z, qx, qy, qz), translation first, as g2o's EdgeSE3.
//  - A measurement is from_from_to: the pose of `to` in the frame of `from`.
//  - Quaternions are normalised; one whose norm is off by more than 1e-3 is refused.
//  - A file holds either SE(2) or SE(3) records, never both.
//  - Errors name FILE:LINE: an unknown tag, a missing or extra field, a number that does not parse
//    or is not finite, a duplicated vertex id, an edge to a vertex that no VERTEX line declares
//    (when the file has VERTEX lines), an edge from a node to itself, an information matrix that is
//    not symmetric positive definite.
//  - When the file has no VERTEX line, nodes are the ids the edges use (sorted), their poses
//    chained over a spanning tree (InitializeBySpanningTree).
//  - Edge kinds are not in g2o: to == from + 1 is odometry, anything else a (switchable) loop.
//
// TORO 2D: VERTEX2 id x y theta; EDGE2 from to dx dy dtheta Ixx Ixy Iyy Itt Ixt Iyt. The same rules
// apply. (TORO's 3D records VERTEX3/EDGE3 are refused as unsupported.)
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string_view>
#include <unordered_map>

#include "common/error.h"
#include "common/file_io.h"
#include "formats/posegraph/posegraph.h"

namespace strata::posegraph {
namespace fs = std::filesystem;

namespace {

enum class Syntax { kG2o, kToro };

std::vector<std::string_view> SplitFields(std::string_view line) {
  std::vector<std::string_view> fields;
  size_t i = 0;
  auto space = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; };
  while (i < line.size()) {
    while (i < line.size() && space(line[i])) ++i;
    const size_t start = i;
    while (i < line.size() && !space(line[i])) ++i;
    if (i > start) fields.push_back(line.substr(start, i - start));
  }
  return fields;
}

std::string Quoted(std::string_view token) {
  if (token.size() > 40) return "'" + std::string(token.substr(0, 40)) + "...'";
  return "'" + std::string(token) + "'";
}

class LineParser {
 public:
  LineParser(const fs::path& name, int64_t line, const std::vector<std::string_view>& fields)
      : name_(name), line_(line), fields_(fields) {}

  // Checks the record has exactly `count` fields after its tag.
  void ExpectCount(size_t count) const {
    const size_t have = fields_.size() - 1;
    if (have < count) {
      throw ErrorAtLine(name_, line_,
                        std::string(fields_[0]) + " needs " + std::to_string(count) +
                            " fields, found " + std::to_string(have) + " (truncated line?)");
    }
    if (have > count) {
      throw ErrorAtLine(name_, line_,
                        std::string(fields_[0]) + " needs " + std::to_string(count) +
                            " fields, found " + std::to_string(have) + " (extra fields)");
    }
  }
  int64_t Id(size_t i, const char* what) const {
    std::string_view t = fields_[i];
    int64_t v = 0;
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || end != t.data() + t.size()) {
      throw ErrorAtLine(name_, line_,
                        std::string("expected an integer ") + what + ", found " + Quoted(t));
    }
    return v;
  }
  double Number(size_t i, const char* what) const {
    std::string_view t = fields_[i];
    if (!t.empty() && t.front() == '+') t.remove_prefix(1);
    double v = 0;
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || end != t.data() + t.size() || t.empty()) {
      throw ErrorAtLine(
          name_, line_,
          std::string("expected a number for ") + what + ", found " + Quoted(fields_[i]));
    }
    if (!std::isfinite(v)) {
      throw ErrorAtLine(name_, line_, std::string(what) + " is not finite: " + Quoted(fields_[i]));
    }
    return v;
  }
  Eigen::Quaterniond Quaternion(size_t i) const {
    Eigen::Quaterniond q(Number(i + 3, "qw"), Number(i, "qx"), Number(i + 1, "qy"),
                         Number(i + 2, "qz"));
    if (std::abs(q.norm() - 1.0) > 1e-3) {
      throw ErrorAtLine(name_, line_,
                        "quaternion is not unit (norm " + std::to_string(q.norm()) + ")");
    }
    return q.normalized();
  }
  [[noreturn]] void Fail(const std::string& what) const { throw ErrorAtLine(name_, line_, what); }

 private:
  const fs::path& name_;
  int64_t line_;
  const std::vector<std::string_view>& fields_;
};

struct Builder {
  explicit Builder(const fs::path& n) : name(n) {}
  const fs::path& name;
  std::optional<Dimension> dimension;
  std::vector<Node> vertices;
  std::unordered_map<int64_t, int64_t> vertex_line;  // id -> line of its VERTEX record
  std::vector<Edge> edges;
  std::vector<int64_t> edge_lines;

  void SetDimension(Dimension d, const LineParser& p) {
    if (dimension && *dimension != d) p.Fail("mixes SE(2) and SE(3) records");
    dimension = d;
  }
  void AddVertex(Node node, const LineParser& p, int64_t line) {
    const auto [it, inserted] = vertex_line.emplace(node.id, line);
    if (!inserted) {
      p.Fail("duplicated vertex id " + std::to_string(node.id) + " (first at line " +
             std::to_string(it->second) + ")");
    }
    vertices.push_back(std::move(node));
  }
  void AddEdge(Edge edge, const LineParser& p, int64_t line) {
    if (edge.from == edge.to)
      p.Fail("edge connects node " + std::to_string(edge.from) + " to itself");
    edge.kind = (edge.to == edge.from + 1) ? EdgeKind::kOdometry : EdgeKind::kLoop;
    edge.switchable = edge.kind == EdgeKind::kLoop;
    edges.push_back(std::move(edge));
    edge_lines.push_back(line);
  }

  Graph Finish() {
    Graph graph;
    if (!dimension) throw ErrorInFile(name, "no VERTEX or EDGE record: not a pose graph");
    graph.dimension = *dimension;
    if (!vertices.empty()) {
      for (size_t k = 0; k < edges.size(); ++k) {
        for (int64_t id : {edges[k].from, edges[k].to}) {
          if (!vertex_line.count(id)) {
            throw ErrorAtLine(
                name, edge_lines[k],
                "edge refers to vertex " + std::to_string(id) + ", which no VERTEX line declares");
          }
        }
      }
      graph.nodes = std::move(vertices);
      graph.edges = std::move(edges);
    } else {
      std::map<int64_t, bool> ids;
      for (const Edge& e : edges) {
        ids[e.from] = true;
        ids[e.to] = true;
      }
      if (ids.size() > kMaxNodes) throw ErrorInFile(name, "too many nodes");
      graph.nodes.reserve(ids.size());
      for (const auto& [id, unused] : ids) {
        Node n;
        n.id = id;
        graph.nodes.push_back(n);
      }
      graph.edges = std::move(edges);
      InitializeBySpanningTree(graph);
    }
    Validate(graph, name);
    return graph;
  }
};

Graph Parse(std::istream& in, const fs::path& name, Syntax syntax) {
  Builder b(name);
  std::string raw;
  int64_t line_number = 0;
  while (std::getline(in, raw)) {
    ++line_number;
    const std::vector<std::string_view> fields = SplitFields(raw);
    if (fields.empty() || fields[0].front() == '#') continue;
    const LineParser p(name, line_number, fields);
    const std::string_view tag = fields[0];
    if (syntax == Syntax::kG2o && tag == "VERTEX_SE2") {
      p.ExpectCount(4);
      b.SetDimension(Dimension::kSE2, p);
      Node n;
      n.id = p.Id(1, "vertex id");
      n.pose2 = {p.Number(2, "x"), p.Number(3, "y"), p.Number(4, "theta")};
      b.AddVertex(std::move(n), p, line_number);
    } else if (syntax == Syntax::kToro && tag == "VERTEX2") {
      p.ExpectCount(4);
      b.SetDimension(Dimension::kSE2, p);
      Node n;
      n.id = p.Id(1, "vertex id");
      n.pose2 = {p.Number(2, "x"), p.Number(3, "y"), p.Number(4, "theta")};
      b.AddVertex(std::move(n), p, line_number);
    } else if ((syntax == Syntax::kG2o && tag == "EDGE_SE2") ||
               (syntax == Syntax::kToro && tag == "EDGE2")) {
      p.ExpectCount(11);
      b.SetDimension(Dimension::kSE2, p);
      Edge e;
      e.from = p.Id(1, "edge from id");
      e.to = p.Id(2, "edge to id");
      e.measurement2 = {p.Number(3, "dx"), p.Number(4, "dy"), p.Number(5, "dtheta")};
      double v[6];
      for (int k = 0; k < 6; ++k) v[k] = p.Number(6 + k, "information entry");
      Eigen::Matrix3d& I = e.information2;
      if (syntax == Syntax::kG2o) {  // I11 I12 I13 I22 I23 I33
        I << v[0], v[1], v[2], v[1], v[3], v[4], v[2], v[4], v[5];
      } else {  // Ixx Ixy Iyy Itt Ixt Iyt
        I << v[0], v[1], v[4], v[1], v[2], v[5], v[4], v[5], v[3];
      }
      if (!InformationIsUsable(I))
        p.Fail("information matrix is not symmetric with positive-definite blocks");
      b.AddEdge(std::move(e), p, line_number);
    } else if (syntax == Syntax::kG2o && tag == "VERTEX_SE3:QUAT") {
      p.ExpectCount(8);
      b.SetDimension(Dimension::kSE3, p);
      Node n;
      n.id = p.Id(1, "vertex id");
      n.pose3.translation() = Eigen::Vector3d(p.Number(2, "x"), p.Number(3, "y"), p.Number(4, "z"));
      n.pose3.linear() = p.Quaternion(5).toRotationMatrix();
      b.AddVertex(std::move(n), p, line_number);
    } else if (syntax == Syntax::kG2o && tag == "EDGE_SE3:QUAT") {
      p.ExpectCount(30);
      b.SetDimension(Dimension::kSE3, p);
      Edge e;
      e.from = p.Id(1, "edge from id");
      e.to = p.Id(2, "edge to id");
      e.measurement3.translation() =
          Eigen::Vector3d(p.Number(3, "dx"), p.Number(4, "dy"), p.Number(5, "dz"));
      e.measurement3.linear() = p.Quaternion(6).toRotationMatrix();
      size_t k = 10;
      for (int r = 0; r < 6; ++r) {
        for (int c = r; c < 6; ++c) {
          e.information3(r, c) = e.information3(c, r) = p.Number(k++, "information entry");
        }
      }
      if (!InformationIsUsable(e.information3)) {
        p.Fail("information matrix is not symmetric with positive-definite blocks");
      }
      b.AddEdge(std::move(e), p, line_number);
    } else if (syntax == Syntax::kG2o && tag == "FIX") {
      if (fields.size() < 2) p.Fail("FIX needs at least one id");
      for (size_t k = 1; k < fields.size(); ++k) p.Id(k, "FIX id");
    } else if (syntax == Syntax::kToro && (tag == "VERTEX3" || tag == "EDGE3")) {
      p.Fail("TORO 3D records (" + std::string(tag) + ") are not supported; use g2o EDGE_SE3:QUAT");
    } else {
      p.Fail("unknown record " + Quoted(tag) +
             (syntax == Syntax::kG2o
                  ? " (expected VERTEX_SE2, EDGE_SE2, VERTEX_SE3:QUAT, EDGE_SE3:QUAT, FIX or #)"
                  : " (expected VERTEX2, EDGE2 or #)"));
    }
  }
  if (in.bad()) throw ErrorInFile(name, "read error");
  return b.Finish();
}

Graph ParseFile(const fs::path& path, Syntax syntax) {
  std::istringstream in(ReadFileText(path));
  return Parse(in, path, syntax);
}

// Shortest text that reads back as the same double.
std::string Num(double v) {
  char buffer[64];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof(buffer), v);
  return std::string(buffer, end);
}

void PutQuaternion(std::ostream& out, const Eigen::Isometry3d& p) {
  const Eigen::Quaterniond q(p.linear());
  out << ' ' << Num(p.translation().x()) << ' ' << Num(p.translation().y()) << ' '
      << Num(p.translation().z()) << ' ' << Num(q.x()) << ' ' << Num(q.y()) << ' ' << Num(q.z())
      << ' ' << Num(q.w());
}

}  // namespace

Graph ReadG2o(std::istream& in, const fs::path& name) { return Parse(in, name, Syntax::kG2o); }
Graph ReadG2oFile(const fs::path& path) { return ParseFile(path, Syntax::kG2o); }
Graph ReadToro(std::istream& in, const fs::path& name) { return Parse(in, name, Syntax::kToro); }
Graph ReadToroFile(const fs::path& path) { return ParseFile(path, Syntax::kToro); }

void WriteG2o(std::ostream& out, const Graph& graph) {
  if (graph.is_se2()) {
    for (const Node& n : graph.nodes) {
      out << "VERTEX_SE2 " << n.id << ' ' << Num(n.pose2.x) << ' ' << Num(n.pose2.y) << ' '
          << Num(n.pose2.yaw) << '\n';
    }
    for (const Edge& e : graph.edges) {
      const Eigen::Matrix3d& I = e.information2;
      out << "EDGE_SE2 " << e.from << ' ' << e.to << ' ' << Num(e.measurement2.x) << ' '
          << Num(e.measurement2.y) << ' ' << Num(e.measurement2.yaw);
      for (int r = 0; r < 3; ++r) {
        for (int c = r; c < 3; ++c) out << ' ' << Num(I(r, c));
      }
      out << '\n';
    }
  } else {
    for (const Node& n : graph.nodes) {
      out << "VERTEX_SE3:QUAT " << n.id;
      PutQuaternion(out, n.pose3);
      out << '\n';
    }
    for (const Edge& e : graph.edges) {
      out << "EDGE_SE3:QUAT " << e.from << ' ' << e.to;
      PutQuaternion(out, e.measurement3);
      for (int r = 0; r < 6; ++r) {
        for (int c = r; c < 6; ++c) out << ' ' << Num(e.information3(r, c));
      }
      out << '\n';
    }
  }
}

void WriteG2oFile(const fs::path& path, const Graph& graph) {
  WriteFileAtomic(path, [&](std::ostream& out) { WriteG2o(out, graph); });
}

void WriteToro(std::ostream& out, const Graph& graph) {
  if (!graph.is_se2()) throw Error("TORO output supports SE(2) graphs only");
  for (const Node& n : graph.nodes) {
    out << "VERTEX2 " << n.id << ' ' << Num(n.pose2.x) << ' ' << Num(n.pose2.y) << ' '
        << Num(n.pose2.yaw) << '\n';
  }
  for (const Edge& e : graph.edges) {
    const Eigen::Matrix3d& I = e.information2;
    out << "EDGE2 " << e.from << ' ' << e.to << ' ' << Num(e.measurement2.x) << ' '
        << Num(e.measurement2.y) << ' ' << Num(e.measurement2.yaw) << ' ' << Num(I(0, 0)) << ' '
        << Num(I(0, 1)) << ' ' << Num(I(1, 1)) << ' ' << Num(I(2, 2)) << ' ' << Num(I(0, 2)) << ' '
        << Num(I(1, 2)) << '\n';
  }
}

}  // namespace strata::posegraph
