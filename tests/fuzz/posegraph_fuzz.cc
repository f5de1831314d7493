// Fuzz target: the pose-graph readers (formats/posegraph). Selector: 0 graph.pgr bytes
// (DecodeGraph), 1 g2o text, 2 TORO text, 3 a folder's manifest.json beside a valid graph.pgr.
// A graph that is read is also validated and written back (the writers must take anything the
// readers accept).
#include <sstream>

#include "common/file_io.h"
#include "formats/posegraph/posegraph.h"
#include "tests/fuzz/fuzz_support.h"

namespace strata::fuzz {
namespace fs = std::filesystem;
namespace {

posegraph::Graph SampleGraph(posegraph::Dimension dimension) {
  posegraph::Graph g;
  g.dimension = dimension;
  for (int i = 0; i < 3; ++i) {
    posegraph::Node n;
    n.id = i;
    n.stamp = 1.0 + 0.1 * i;
    n.pose2 = {0.5 * i, 0.1 * i, 0.2 * i};
    n.pose3.translation() = Eigen::Vector3d(0.5 * i, 0.1 * i, 0.0);
    g.nodes.push_back(n);
  }
  for (int i = 0; i < 3; ++i) {
    posegraph::Edge e;
    e.from = i;
    e.to = (i + 1) % 3;
    e.kind = i == 2 ? posegraph::EdgeKind::kLoop : posegraph::EdgeKind::kOdometry;
    e.switchable = i == 2;
    e.measurement2 = {0.5, 0.1, 0.2};
    e.measurement3.translation() = Eigen::Vector3d(0.5, 0.1, 0.0);
    g.edges.push_back(e);
  }
  return g;
}

const fs::path& FolderWithGraph() {
  static const fs::path dir = [] {
    const fs::path d = ScratchFolder() / "base-graph";
    ResetFolder(d);
    Manifest m;
    m.tool = "strata-fuzz";
    posegraph::WriteGraphFolder(d, SampleGraph(posegraph::Dimension::kSE2), m);
    return d;
  }();
  return dir;
}

std::string Text(const std::vector<uint8_t>& bytes) { return {bytes.begin(), bytes.end()}; }

void RoundTrip(const posegraph::Graph& g, const fs::path& name) {
  posegraph::Validate(g, name);
  posegraph::DecodeGraph(posegraph::EncodeGraph(g), name);
  std::ostringstream g2o;
  posegraph::WriteG2o(g2o, g);
}

}  // namespace

std::vector<Seed> Seeds() {
  std::vector<Seed> seeds;
  for (auto d : {posegraph::Dimension::kSE2, posegraph::Dimension::kSE3}) {
    const std::string suffix = d == posegraph::Dimension::kSE2 ? "se2" : "se3";
    const posegraph::Graph g = SampleGraph(d);
    seeds.push_back({"seed-" + suffix + ".pgr", WithSelector(0, Text(posegraph::EncodeGraph(g)))});
    std::ostringstream g2o;
    posegraph::WriteG2o(g2o, g);
    seeds.push_back({"seed-" + suffix + ".g2o", WithSelector(1, g2o.str())});
  }
  std::ostringstream toro;
  posegraph::WriteToro(toro, SampleGraph(posegraph::Dimension::kSE2));
  seeds.push_back({"seed-se2.graph", WithSelector(2, toro.str())});
  seeds.push_back(
      {"seed-manifest.json", WithSelector(3, ReadFileText(FolderWithGraph() / "manifest.json"))});
  return seeds;
}

}  // namespace strata::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace strata::fuzz;
  using namespace strata::posegraph;
  const Selected in = Select(data, size, 4);
  Guard([&] {
    Graph g;
    switch (in.selector) {
      case 0:
        g = DecodeGraph(std::vector<uint8_t>(in.rest.begin(), in.rest.end()), "fuzz.pgr");
        break;
      case 1: {
        std::istringstream s{std::string(in.rest)};
        g = ReadG2o(s, "fuzz.g2o");
        break;
      }
      case 2: {
        std::istringstream s{std::string(in.rest)};
        g = ReadToro(s, "fuzz.graph");
        break;
      }
      default: {
        const std::filesystem::path dir = ScratchFolder() / "graph";
        ResetFolder(dir);
        std::filesystem::copy_file(FolderWithGraph() / kGraphFileName, dir / kGraphFileName);
        WriteBytes(dir / "manifest.json", in.rest);
        g = ReadGraphFolder(dir);
      }
    }
    RoundTrip(g, "fuzz");
  });
  return 0;
}
