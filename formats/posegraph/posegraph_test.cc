#include "formats/posegraph/posegraph.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "common/error.h"
#include "common/file_io.h"
#include "tests/support/testing.h"

namespace strata::posegraph {
namespace {
namespace fs = std::filesystem;

Graph ParseG2o(const std::string& text) {
  std::istringstream in(text);
  return ReadG2o(in, "mem.g2o");
}

// The message of the Error that parsing `text` throws ("" if it does not throw).
std::string G2oError(const std::string& text) {
  try {
    ParseG2o(text);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

Graph SmallSe2() {
  return ParseG2o(
      "VERTEX_SE2 0 0 0 0\n"
      "VERTEX_SE2 1 1 0 0.1\n"
      "VERTEX_SE2 2 2 0.5 0.2\n"
      "EDGE_SE2 0 1 1 0 0.1 10 1 0.5 20 0.25 30\n"
      "EDGE_SE2 1 2 1.01 0.4 0.1 10 0 0 10 0 100\n"
      "EDGE_SE2 0 2 2.1 0.5 0.2 5 0 0 5 0 50\n");
}

struct Expected {
  const char* path;
  Dimension dimension;
  size_t nodes;
  size_t edges;
};

// Counts from ../shared/data/SOURCES.md (kitti node counts: distinct ids of the edges).
const Expected kAll[] = {
    {"posegraphs/sesync/intel.g2o", Dimension::kSE2, 1728, 2512},
    {"posegraphs/sesync/CSAIL.g2o", Dimension::kSE2, 1045, 1172},
    {"posegraphs/sesync/MIT.g2o", Dimension::kSE2, 808, 827},
    {"posegraphs/sesync/manhattan.g2o", Dimension::kSE2, 3500, 5453},
    {"posegraphs/sesync/city10000.g2o", Dimension::kSE2, 10000, 20687},
    {"posegraphs/sesync/kitti_00.g2o", Dimension::kSE2, 4541, 4677},
    {"posegraphs/sesync/kitti_02.g2o", Dimension::kSE2, 4661, 4703},
    {"posegraphs/sesync/kitti_05.g2o", Dimension::kSE2, 2761, 2826},
    {"posegraphs/sesync/sphere2500.g2o", Dimension::kSE3, 2500, 4949},
    {"posegraphs/sesync/torus3D.g2o", Dimension::kSE3, 5000, 9048},
    {"posegraphs/sesync/parking-garage.g2o", Dimension::kSE3, 1661, 6275},
    {"posegraphs/sesync/cubicle.g2o", Dimension::kSE3, 5750, 16869},
    {"posegraphs/sesync/sphere_bignoise_vertex3.g2o", Dimension::kSE3, 2200, 8647},
    {"posegraphs/sesync/smallGrid3D.g2o", Dimension::kSE3, 125, 297},
    {"posegraphs/sesync/tinyGrid3D.g2o", Dimension::kSE3, 9, 11},
    {"posegraphs/carlone/input_INTEL_g2o.g2o", Dimension::kSE2, 1228, 1483},
    {"posegraphs/carlone/input_M3500_g2o.g2o", Dimension::kSE2, 3500, 5453},
    {"posegraphs/carlone/input_M3500b_g2o.g2o", Dimension::kSE2, 3500, 5453},
    {"posegraphs/toro/CSAIL_P_toro.graph", Dimension::kSE2, 1045, 1172},
    {"posegraphs/toro/FRH_P_toro.graph", Dimension::kSE2, 1316, 2820},
};

TEST(PoseGraphRealData, EveryBenchmarkFileLoadsWithItsCounts) {
  STRATA_DATA_OR_SKIP(root, "posegraphs");
  size_t files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (entry.is_regular_file()) ++files;
  }
  EXPECT_EQ(files, std::size(kAll)) << "a file in posegraphs/ is not covered by this test";
  for (const Expected& e : kAll) {
    SCOPED_TRACE(e.path);
    const fs::path path = testing::DataPath(e.path);
    ASSERT_FALSE(path.empty());
    const Graph g = ReadAnyGraph(path);
    EXPECT_EQ(g.dimension, e.dimension);
    EXPECT_EQ(g.nodes.size(), e.nodes);
    EXPECT_EQ(g.edges.size(), e.edges);
  }
}

// CSAIL.g2o has no VERTEX lines; CSAIL_P_toro.graph has the same edges and vertices made by
// chaining the odometry, so our spanning-tree initialisation must reproduce them.
TEST(PoseGraphRealData, ChainedCsailMatchesToroVertices) {
  STRATA_DATA_OR_SKIP(g2o, "posegraphs/sesync/CSAIL.g2o");
  STRATA_DATA_OR_SKIP(toro, "posegraphs/toro/CSAIL_P_toro.graph");
  const Graph a = ReadG2oFile(g2o);
  const Graph b = ReadToroFile(toro);
  ASSERT_EQ(a.nodes.size(), b.nodes.size());
  double worst = 0;
  for (size_t i = 0; i < a.nodes.size(); ++i) {
    ASSERT_EQ(a.nodes[i].id, b.nodes[i].id);
    worst = std::max({worst, std::abs(a.nodes[i].pose2.x - b.nodes[i].pose2.x),
                      std::abs(a.nodes[i].pose2.y - b.nodes[i].pose2.y),
                      std::abs(NormalizeAngle(a.nodes[i].pose2.yaw - b.nodes[i].pose2.yaw))});
  }
  EXPECT_LT(worst, 1e-3);
  // Same rotational information in both files: TORO's 4th entry is g2o's 6th.
  EXPECT_DOUBLE_EQ(a.edges[0].information2(2, 2), 6065.357771);
  EXPECT_DOUBLE_EQ(b.edges[0].information2(2, 2), 6065.357771);
}

TEST(PoseGraphRealData, BinaryAndG2oRoundTripsOnSphere) {
  STRATA_DATA_OR_SKIP(path, "posegraphs/sesync/sphere2500.g2o");
  const Graph g = ReadG2oFile(path);
  const std::vector<uint8_t> bytes = EncodeGraph(g);
  const Graph back = DecodeGraph(bytes, "mem.pgr");
  EXPECT_EQ(EncodeGraph(back), bytes);
  std::ostringstream out;
  WriteG2o(out, g);
  const Graph text = ParseG2o(out.str());
  ASSERT_EQ(text.nodes.size(), g.nodes.size());
  ASSERT_EQ(text.edges.size(), g.edges.size());
  for (size_t i = 0; i < g.nodes.size(); ++i) {
    EXPECT_LT((text.nodes[i].pose3.matrix() - g.nodes[i].pose3.matrix()).cwiseAbs().maxCoeff(),
              1e-14);
  }
  for (size_t i = 0; i < g.edges.size(); ++i) {
    EXPECT_EQ(text.edges[i].information3, g.edges[i].information3);
  }
}

TEST(PoseGraphG2o, ParsesSe2AndKinds) {
  const Graph g = SmallSe2();
  ASSERT_EQ(g.nodes.size(), 3u);
  ASSERT_EQ(g.edges.size(), 3u);
  EXPECT_EQ(g.edges[0].kind, EdgeKind::kOdometry);
  EXPECT_FALSE(g.edges[0].switchable);
  EXPECT_EQ(g.edges[2].kind, EdgeKind::kLoop);
  EXPECT_TRUE(g.edges[2].switchable);
  // I11 I12 I13 I22 I23 I33.
  Eigen::Matrix3d expected;
  expected << 10, 1, 0.5, 1, 20, 0.25, 0.5, 0.25, 30;
  EXPECT_EQ(g.edges[0].information2, expected);
  EXPECT_DOUBLE_EQ(g.nodes[2].pose2.y, 0.5);
}

TEST(PoseGraphG2o, WriterRoundTripsDoublesExactly) {
  Graph g = SmallSe2();
  g.nodes[1].pose2.x = 0.1 + 0.2;  // not representable in few digits
  g.edges[1].measurement2.yaw = 1.0 / 3.0;
  std::ostringstream out;
  WriteG2o(out, g);
  const Graph back = ParseG2o(out.str());
  EXPECT_EQ(EncodeGraph(back), EncodeGraph(g)) << out.str();
  // Our writer's text is itself a fixed point.
  std::ostringstream again;
  WriteG2o(again, back);
  EXPECT_EQ(again.str(), out.str());
  EXPECT_EQ(out.str().substr(0, 19), "VERTEX_SE2 0 0 0 0\n");
}

TEST(PoseGraphG2o, EdgesOnlyAreChained) {
  const Graph g = ParseG2o(
      "# comment\n"
      "EDGE_SE2 0 1 1 0 1.5707963267948966 1 0 0 1 0 1\n"
      "\n"
      "EDGE_SE2 1 2 1 0 0 1 0 0 1 0 1\n"
      "EDGE_SE2 2 0 5 5 0 1 0 0 1 0 1\n"
      "FIX 0\n");
  ASSERT_EQ(g.nodes.size(), 3u);
  EXPECT_NEAR(g.nodes[2].pose2.x, 1.0, 1e-12);
  EXPECT_NEAR(g.nodes[2].pose2.y, 1.0, 1e-12);
  EXPECT_NEAR(g.nodes[2].pose2.yaw, 1.5707963267948966, 1e-12);
}

TEST(PoseGraphG2o, Se3EdgesOnlyAreChained) {
  // 90 degrees about z, then 1 m forward: node 2 lands at (1, 1, 0).
  const Graph g = ParseG2o(
      "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0.70710678118654752 0.70710678118654752 "
      "1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 1 0 0 1 0 1\n"
      "EDGE_SE3:QUAT 1 2 1 0 0 0 0 0 1 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 1 0 0 1 0 1\n");
  ASSERT_EQ(g.dimension, Dimension::kSE3);
  EXPECT_LT((g.nodes[2].pose3.translation() - Eigen::Vector3d(1, 1, 0)).norm(), 1e-12);
}

TEST(PoseGraphToro, InformationOrderDiffersFromG2o) {
  std::istringstream in(
      "VERTEX2 0 0 0 0\nVERTEX2 1 1 0 0\n"
      "EDGE2 0 1 1 0 0 10 1 20 30 0.5 0.25\n");
  const Graph g = ReadToro(in, "mem.graph");
  Eigen::Matrix3d expected;
  expected << 10, 1, 0.5, 1, 20, 0.25, 0.5, 0.25, 30;
  EXPECT_EQ(g.edges[0].information2, expected);
  std::ostringstream out;
  WriteToro(out, g);
  EXPECT_EQ(out.str(), "VERTEX2 0 0 0 0\nVERTEX2 1 1 0 0\nEDGE2 0 1 1 0 0 10 1 20 30 0.5 0.25\n");
}

TEST(PoseGraphG2o, BadInputNamesFileAndLine) {
  const std::string v = "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\n";
  const std::string info = " 1 0 0 1 0 1\n";
  struct Case {
    std::string text;
    std::string expected;
  } cases[] = {
      {v + "EDGE_SE2 0 1 1 0 0 1 0 0 1 0\n",
       "mem.g2o:3: EDGE_SE2 needs 11 fields, found 10 (truncated"},
      {v + "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1 7\n",
       "mem.g2o:3: EDGE_SE2 needs 11 fields, found 12 (extra"},
      {v + "VERTEX_XYZ 3 0 0 0\n", "mem.g2o:3: unknown record 'VERTEX_XYZ'"},
      {v + "EDGE_SE2 0 1 nan 0 0" + info, "mem.g2o:3: dx is not finite"},
      {v + "EDGE_SE2 0 1 1 inf 0" + info, "mem.g2o:3: dy is not finite"},
      {v + "EDGE_SE2 0 1 1 0 0x1" + info, "mem.g2o:3: expected a number for dtheta, found '0x1'"},
      {v + "VERTEX_SE2 1 5 5 0\n", "mem.g2o:3: duplicated vertex id 1 (first at line 2)"},
      {v + "EDGE_SE2 0 7 1 0 0" + info,
       "mem.g2o:3: edge refers to vertex 7, which no VERTEX line declares"},
      {v + "EDGE_SE2 1 1 1 0 0" + info, "mem.g2o:3: edge connects node 1 to itself"},
      {v + "EDGE_SE2 0 1 1 0 0 1 0 0 -1 0 1\n",
       "mem.g2o:3: information matrix is not symmetric with positive-definite blocks"},
      {v + "EDGE_SE2 0 1 1 0 0 1 2 0 1 0 1\n",
       "mem.g2o:3: information matrix is not symmetric with positive-definite blocks"},
      {v + "VERTEX_SE3:QUAT 2 0 0 0 0 0 0 1\n", "mem.g2o:3: mixes SE(2) and SE(3) records"},
      {"VERTEX_SE3:QUAT 2 0 0 0 0 0 0 2\n", "mem.g2o:1: quaternion is not unit"},
      {"VERTEX_SE2 x 0 0 0\n", "mem.g2o:1: expected an integer vertex id, found 'x'"},
      {"", "mem.g2o: no VERTEX or EDGE record"},
  };
  for (const Case& c : cases) {
    const std::string message = G2oError(c.text);
    EXPECT_NE(message.find(c.expected), std::string::npos) << "input:\n"
                                                           << c.text << "message: " << message;
  }
}

TEST(PoseGraphFile, EncodingIsFixedAndChecked) {
  const Graph g = SmallSe2();
  const std::vector<uint8_t> bytes = EncodeGraph(g);
  // 32 header + 1 dim + 8 + 3 nodes * 41 + 8 + 3 edges * 90.
  EXPECT_EQ(bytes.size(), 32u + 1 + 8 + 3 * 41 + 8 + 3 * 90);
  EXPECT_EQ(std::string(bytes.begin() + 8, bytes.begin() + 12), "PGRF");
  EXPECT_EQ(bytes[32], 2);
  const Graph back = DecodeGraph(bytes, "mem.pgr");
  EXPECT_EQ(EncodeGraph(back), bytes);
  EXPECT_EQ(back.edges[2].kind, EdgeKind::kLoop);
  EXPECT_TRUE(back.edges[2].switchable);

  auto error_of = [](std::vector<uint8_t> b) -> std::string {
    try {
      DecodeGraph(std::move(b), "bad.pgr");
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  std::vector<uint8_t> truncated(bytes.begin(), bytes.end() - 5);
  EXPECT_NE(error_of(truncated).find("bad.pgr"), std::string::npos);
  std::vector<uint8_t> kind = bytes;
  kind[8] = 'X';
  EXPECT_NE(error_of(kind).find("expected PGRF"), std::string::npos);
  std::vector<uint8_t> version = bytes;
  version[4] = 9;
  EXPECT_NE(error_of(version).find("major version 9"), std::string::npos);
  std::vector<uint8_t> absurd = bytes;
  for (int i = 0; i < 8; ++i) absurd[33 + i] = 0xff;  // node count 2^64 - 1
  EXPECT_NE(error_of(absurd).find("bad.pgr: offset 33: node count"), std::string::npos);
  std::vector<uint8_t> nan = bytes;
  const size_t yaw_of_node0 = 33 + 8 + 8 + 1 + 8 + 16;
  for (int i = 0; i < 8; ++i) nan[yaw_of_node0 + i] = 0xff;
  EXPECT_NE(error_of(nan).find("bad.pgr: offset " + std::to_string(yaw_of_node0)),
            std::string::npos)
      << error_of(nan);
}

TEST(PoseGraphFile, FolderRoundTripAndChecksum) {
  const fs::path dir = testing::ScratchDir() / "graph";
  Graph g = SmallSe2();
  g.nodes[0].stamp = 12.5;
  Manifest m;
  m.tool = "posegraph_test";
  WriteGraphFolder(dir, g, m);
  const Graph back = ReadAnyGraph(dir);
  EXPECT_EQ(EncodeGraph(back), EncodeGraph(g));
  ASSERT_TRUE(back.nodes[0].stamp.has_value());
  EXPECT_EQ(*back.nodes[0].stamp, 12.5);
  EXPECT_FALSE(back.nodes[1].stamp.has_value());
  const Json manifest = ReadJsonFile(dir / "manifest.json");
  EXPECT_EQ(manifest["format"], "strata.posegraph");
  EXPECT_EQ(manifest["version"], 1);
  EXPECT_EQ(manifest["nodes"], 3);
  // A changed graph file is refused.
  std::vector<uint8_t> bytes = ReadFileBytes(dir / "graph.pgr");
  bytes.back() ^= 1;
  WriteFileAtomic(dir / "graph.pgr",
                  std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  EXPECT_THROW(ReadAnyGraph(dir), Error);
}

TEST(PoseGraphFile, ValidateRejectsBrokenGraphs) {
  Graph g = SmallSe2();
  g.nodes[2].id = 1;
  EXPECT_THROW(Validate(g, "x"), Error);
  g = SmallSe2();
  g.edges[0].to = 42;
  EXPECT_THROW(Validate(g, "x"), Error);
  g = SmallSe2();
  g.edges[0].information2(0, 0) = -1;
  EXPECT_THROW(Validate(g, "x"), Error);
  EXPECT_THROW(ReadAnyGraph("foo.txt"), Error);
}

}  // namespace
}  // namespace strata::posegraph
