#include "formats/cloud/cloud.h"

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <cstring>

#include "common/error.h"
#include "common/file_io.h"
#include "tests/support/testing.h"

namespace strata::cloud {
namespace {
namespace fs = std::filesystem;

TEST(Pcd, ReadsEveryEncodingOfTheSamples) {
  STRATA_DATA_OR_SKIP(root, "pcd_samples");
  struct Case {
    const char* file;
    size_t points;
    uint32_t width, height;
    bool rgb;
  };
  const Case cases[] = {
      {"pcl/octants.pcd", 8, 8, 1, false},             // ascii
      {"pcl/bunny.pcd", 397, 397, 1, false},           // ascii, v.5 header
      {"pcl/colored_cloud.pcd", 1000, 1, 1000, true},  // binary, rgb as U
      {"pcl/car6.pcd", 10031, 10031, 1, false},        // binary_compressed
      {"pcl/milk_color.pcd", 13704, 13704, 1, true},   // binary_compressed rgba
      {"pcl/pcl_logo.pcd", 12909, 12909, 1, true},     // rgb packed as float
      {"pcl/table_scene_mug_stereo_textured.pcd", 640 * 480, 640, 480, true},  // organised, NaN
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.file);
    const Cloud cloud = ReadPcd(root / c.file);
    EXPECT_EQ(cloud.points.size(), c.points);
    EXPECT_EQ(cloud.width, c.width);
    EXPECT_EQ(cloud.height, c.height);
    EXPECT_EQ(cloud.has_rgb, c.rgb);
  }
  const Cloud mug = ReadPcd(root / "pcl/table_scene_mug_stereo_textured.pcd");
  size_t nan = 0;
  for (const Point& p : mug.points) nan += std::isnan(p.x);
  EXPECT_GT(nan, 10000u);
  EXPECT_LT(nan, mug.points.size());
  const Cloud milk = ReadPcd(root / "pcl/milk_color.pcd");
  uint64_t colour = 0;
  for (const Point& p : milk.points) colour += p.r + p.g + p.b;
  EXPECT_GT(colour, 0u);
}

Cloud Sample() {
  Cloud c;
  for (int i = 0; i < 100; ++i) {
    Point p;
    p.x = 0.01f * i;
    p.y = -0.5f + 0.02f * i;
    p.z = 1.0f + 0.001f * i;
    p.r = static_cast<uint8_t>(i);
    p.g = static_cast<uint8_t>(255 - i);
    p.b = 7;
    p.label = i % 3;
    c.points.push_back(p);
  }
  c.width = 100;
  return c;
}

TEST(Pcd, WriteReadRoundTripAndPclTools) {
  const fs::path dir = testing::ScratchDir();
  const Cloud c = Sample();
  WritePcd(dir / "c.pcd", c, "test cloud");
  const std::string text = ReadFileText(dir / "c.pcd");
  EXPECT_NE(text.find("# strata.cloud 1\n# test cloud\n"), std::string::npos);
  EXPECT_NE(text.find("FIELDS x y z rgba label"), std::string::npos);
  EXPECT_NE(text.find("DATA binary_compressed"), std::string::npos);
  const Cloud d = ReadPcd(dir / "c.pcd");
  ASSERT_EQ(d.points.size(), 100u);
  EXPECT_TRUE(d.has_rgb);
  EXPECT_TRUE(d.has_label);
  for (size_t i = 0; i < 100; ++i) {
    EXPECT_EQ(d.points[i].x, c.points[i].x);
    EXPECT_EQ(d.points[i].z, c.points[i].z);
    EXPECT_EQ(d.points[i].r, c.points[i].r);
    EXPECT_EQ(d.points[i].g, c.points[i].g);
    EXPECT_EQ(d.points[i].label, c.points[i].label);
  }
  // Deterministic bytes.
  WritePcd(dir / "c2.pcd", c, "test cloud");
  EXPECT_EQ(ReadFileBytes(dir / "c.pcd"), ReadFileBytes(dir / "c2.pcd"));
  // PCL's own tool opens it: pcd -> ply (ascii), 100 vertices.
  if (!fs::exists("/usr/bin/pcl_pcd2ply")) GTEST_SKIP() << "pcl-tools not installed";
  const auto r = testing::RunCommand("/usr/bin/pcl_pcd2ply -format 0 " + (dir / "c.pcd").string() +
                                     " " + (dir / "c.ply").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  const std::string ply = ReadFileText(dir / "c.ply");
  EXPECT_NE(ply.find("element vertex 100"), std::string::npos) << ply.substr(0, 300);
  EXPECT_NE(ply.find("property uint label"), std::string::npos) << ply.substr(0, 400);
}

TEST(Pcd, RefusesBadHeaders) {
  const fs::path dir = testing::ScratchDir();
  auto error = [&](const std::string& text) {
    WriteFileAtomic(dir / "bad.pcd", text);
    try {
      ReadPcd(dir / "bad.pcd");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string head = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";
  // Refused at the line that declares the size (issue 9), before allocating.
  EXPECT_NE(error(head + "WIDTH 1000000000\nHEIGHT 1\nPOINTS 1000000000\nDATA binary\n")
                .find("bad.pcd:8: PCD declares 1000000000 points, more than 268435456"),
            std::string::npos);
  // WIDTH x HEIGHT wrapped to 0 in 64 bits and passed the checks before.
  EXPECT_NE(error(head + "WIDTH 4294967296\nHEIGHT 4294967296\nDATA binary\n")
                .find("bad.pcd:6: PCD declares 4294967296 points (WIDTH)"),
            std::string::npos);
  EXPECT_NE(error(head + "WIDTH 20000\nHEIGHT 20000\nDATA binary\n")
                .find("bad.pcd:6: PCD declares 400000000 points (WIDTH x HEIGHT)"),
            std::string::npos);
  EXPECT_NE(error(head + "WIDTH 10\nHEIGHT 1\nPOINTS 10\nDATA binary\nabc").find("need 120"),
            std::string::npos);
  EXPECT_NE(
      error(head + "WIDTH 10\nHEIGHT 2\nPOINTS 10\nDATA ascii\n").find("bad.pcd:8: PCD header"),
      std::string::npos);
  EXPECT_NE(
      error("VERSION 0.7\nFIELDS a b\nSIZE 4 4\nTYPE F F\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2\n")
          .find("no x y z"),
      std::string::npos);
  EXPECT_NE(error(head + "WIDTH 1\nPOINTS 1\n").find("no DATA"), std::string::npos);
  EXPECT_NE(error("garbage").find("bad.pcd"), std::string::npos);
}

TEST(OctoMap, BtAndOtOpenInOctomapTools) {
  const fs::path dir = testing::ScratchDir();
  OctoMapBuilder builder(0.05);
  // A wall at x = 2 m seen from the origin.
  std::vector<Eigen::Vector3f> wall;
  std::vector<std::array<uint8_t, 3>> colors;
  for (float y = -0.5f; y <= 0.5f; y += 0.02f) {
    for (float z = 0.0f; z <= 1.0f; z += 0.02f) {
      wall.emplace_back(2.02f, y, z);
      colors.push_back({200, 10, 10});
    }
  }
  builder.InsertScan(wall, colors, Eigen::Vector3f(0, 0, 0.5f));
  EXPECT_GT(builder.occupied_leaf_count(), 300u);
  builder.WriteBt(dir / "m.bt");
  builder.WriteOt(dir / "m.ot");
  double resolution = 0;
  const auto occupied = ReadBtOccupied(dir / "m.bt", &resolution);
  EXPECT_DOUBLE_EQ(resolution, 0.05);
  ASSERT_FALSE(occupied.empty());
  for (const auto& c : occupied) EXPECT_NEAR(c.x(), 2.025, 0.051);
  if (!fs::exists("/usr/bin/bt2vrml")) GTEST_SKIP() << "octomap-tools not installed";
  const auto vrml = testing::RunCommand("/usr/bin/bt2vrml " + (dir / "m.bt").string());
  EXPECT_EQ(vrml.exit_code, 0) << vrml.output;
  EXPECT_TRUE(fs::exists(dir / "m.bt.wrl")) << vrml.output;
  const auto convert = testing::RunCommand("/usr/bin/convert_octree " + (dir / "m.ot").string() +
                                           " " + (dir / "m2.ot").string());
  EXPECT_EQ(convert.exit_code, 0) << convert.output;
  EXPECT_NE(convert.output.find("ColorOcTree"), std::string::npos) << convert.output;
  // convert_octree reads the binary .bt (OcTree) and writes it as a general tree.
  const auto from_bt = testing::RunCommand("/usr/bin/convert_octree " + (dir / "m.bt").string() +
                                           " " + (dir / "m3.ot").string());
  EXPECT_EQ(from_bt.exit_code, 0) << from_bt.output;
  EXPECT_NE(from_bt.output.find("Reading binary octree type OcTree"), std::string::npos)
      << from_bt.output;
}

// octomap.bt holds the bytes of OctoMap's own OcTree fed the same scans by insertPointCloud
// (discretized), written as the stage writes it (maximum likelihood, pruned): the occupancy copy
// of the one ColorOcTree and the key order of a scan's updates change nothing. A leaf count
// asked for between scans does not leave the copy behind the later ones.
TEST(OctoMap, BtIsTheBytesOfOctoMapsOwnOcTree) {
  const fs::path dir = testing::ScratchDir();
  OctoMapBuilder builder(0.05);
  octomap::OcTree reference(0.05);
  struct Scan {
    Eigen::Vector3f origin;
    std::vector<Eigen::Vector3f> points;
  };
  std::vector<Scan> scans(3);
  scans[0].origin = {0, 0, 0.5f};
  scans[1].origin = {0.5f, 0.3f, 1.0f};
  scans[2].origin = {1.0f, 0.8f, 0.6f};
  for (int s = 0; s < 3; ++s) {
    for (float a = -0.6f; a <= 0.6f; a += 0.013f) {
      for (float b = 0.0f; b <= 1.2f; b += 0.017f) {
        scans[s].points.emplace_back(2.02f + 0.01f * s, a, b);         // a wall
        scans[s].points.emplace_back(0.2f + b, a + 0.1f * s, 0.004f);  // the floor
      }
    }
  }
  size_t first_count = 0;
  for (const Scan& scan : scans) {
    const std::vector<std::array<uint8_t, 3>> colors(scan.points.size(), {90, 120, 200});
    builder.InsertScan(scan.points, colors, scan.origin);
    if (first_count == 0) first_count = builder.occupied_leaf_count();
    octomap::Pointcloud cloud;
    for (const auto& p : scan.points) cloud.push_back(p.x(), p.y(), p.z());
    reference.insertPointCloud(cloud,
                               octomap::point3d(scan.origin.x(), scan.origin.y(), scan.origin.z()),
                               -1, false, true);
  }
  EXPECT_GT(builder.occupied_leaf_count(), first_count);
  builder.WriteBt(dir / "ours.bt");
  reference.updateInnerOccupancy();
  reference.toMaxLikelihood();
  reference.prune();
  ASSERT_TRUE(reference.writeBinaryConst((dir / "theirs.bt").string()));
  const std::vector<uint8_t> ours = ReadFileBytes(dir / "ours.bt");
  EXPECT_GT(ours.size(), 1000u);
  EXPECT_EQ(ours, ReadFileBytes(dir / "theirs.bt"));
  EXPECT_EQ(builder.leaf_count(), reference.getNumLeafNodes());
}

}  // namespace
}  // namespace strata::cloud
