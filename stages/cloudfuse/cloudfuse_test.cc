#include "stages/cloudfuse/cloudfuse.h"

#include <gtest/gtest.h>

#include <cmath>
#include <unordered_set>

#include "common/file_io.h"
#include "common/manifest.h"
#include "formats/cloud/cloud.h"
#include "formats/features/features.h"
#include "formats/posegraph/posegraph.h"
#include "formats/trajectory/tum.h"
#include "stages/extract/extract.h"
#include "stages/match/visual/visual_match.h"
#include "tests/support/rgbd_testing.h"
#include "tests/support/testing.h"

namespace strata::cloudfuse {
namespace {
namespace fs = std::filesystem;

// Share of b's points within `radius` (approximately: same or neighbouring cell of a grid of
// that size) of a point of a.
double Overlap(const std::vector<Eigen::Vector3f>& a, const std::vector<Eigen::Vector3f>& b,
               float radius) {
  auto key = [&](int x, int y, int z) {
    return (static_cast<uint64_t>(x + (1 << 20)) << 42) |
           (static_cast<uint64_t>(y + (1 << 20)) << 21) | static_cast<uint64_t>(z + (1 << 20));
  };
  std::unordered_set<uint64_t> cells;
  for (const auto& p : a) {
    cells.insert(key(int(std::floor(p.x() / radius)), int(std::floor(p.y() / radius)),
                     int(std::floor(p.z() / radius))));
  }
  size_t hit = 0;
  for (const auto& p : b) {
    const int x = int(std::floor(p.x() / radius)), y = int(std::floor(p.y() / radius)),
              z = int(std::floor(p.z() / radius));
    bool found = false;
    for (int dx = -1; dx <= 1 && !found; ++dx)
      for (int dy = -1; dy <= 1 && !found; ++dy)
        for (int dz = -1; dz <= 1 && !found; ++dz) found = cells.count(key(x + dx, y + dy, z + dz));
    hit += found;
  }
  return b.empty() ? 0.0 : static_cast<double>(hit) / b.size();
}

TEST(CloudFuse, IclFusedFramesOverlapAndToolsOpenOutputs) {
  STRATA_DATA_OR_SKIP(data, "icl_livingroom1_micro");
  const fs::path dir = testing::ScratchDir();
  rgbd_testing::MakeTumStyleLog(data, dir / "log", "", 60);
  extract::Options eo;
  eo.log = dir / "log";
  eo.out = dir / "extract";
  eo.progress = false;
  extract::Run(eo);
  match::visual::Options mo;
  mo.features = dir / "extract";
  mo.out = dir / "graph";
  mo.progress = false;
  mo.icp = false;  // RANSAC poses only: keeps this test fast (ICP is tested in visual_match_test)
  match::visual::Run(mo);
  const posegraph::Graph graph = posegraph::ReadGraphFolder(dir / "graph");
  // Consecutive node clouds, moved by the front-end poses, overlap; without poses they do less.
  double worst = 1.0, worst_identity = 1.0, mean = 0, mean_identity = 0;
  for (size_t i = 0; i + 1 < graph.nodes.size(); ++i) {
    const auto a = features::ReadNodeCloud(dir / "extract" / features::NodeCloudPath(i));
    const auto b = features::ReadNodeCloud(dir / "extract" / features::NodeCloudPath(i + 1));
    std::vector<Eigen::Vector3f> pa, pb;
    for (const auto& p : a.points) pa.push_back((graph.nodes[i].pose3.cast<float>()) * p);
    for (const auto& p : b.points) pb.push_back((graph.nodes[i + 1].pose3.cast<float>()) * p);
    const double o = Overlap(pa, pb, 0.01f), oi = Overlap(a.points, b.points, 0.01f);
    worst = std::min(worst, o);
    worst_identity = std::min(worst_identity, oi);
    mean += o / (graph.nodes.size() - 1);
    mean_identity += oi / (graph.nodes.size() - 1);
  }
  std::printf(
      "icl overlap at 1 cm of consecutive node clouds: mean %.3f worst %.3f "
      "(identity poses: mean %.3f worst %.3f)\n",
      mean, worst, mean_identity, worst_identity);
  EXPECT_GT(worst, 0.85);
  EXPECT_GT(mean, 0.93);
  EXPECT_GT(mean - mean_identity, 0.05);

  Options o;
  o.graph = dir / "graph";
  o.features = dir / "extract";
  o.out = dir / "map";
  o.progress = false;
  o.up = Eigen::Vector3d(0, -1, 0);  // map = first camera frame (optical, y down)
  const Summary s = cloudfuse::Run(o);
  std::printf(
      "icl fused: %zu nodes, %zu points in, %zu voxels, %zu written (%zu ground, %zu "
      "obstacle, %zu unknown), floor %.3f m, %zu octomap leaves\n",
      s.nodes, s.input_points, s.voxels, s.points, s.ground, s.obstacle, s.unknown,
      s.floor_height_m, s.octomap_leaves);
  EXPECT_EQ(s.nodes, 60u);
  EXPECT_LT(s.voxels, s.input_points / 5);  // overlapping frames fuse into the same voxels
  EXPECT_GT(s.points, s.voxels * 9 / 10);
  const cloud::Cloud c = cloud::ReadPcd(dir / "map/cloud.pcd");
  EXPECT_EQ(c.points.size(), s.points);
  EXPECT_TRUE(c.has_label);
  // Deterministic.
  o.out = dir / "map2";
  cloudfuse::Run(o);
  for (const char* f : {"cloud.pcd", "octomap.bt", "octomap.ot", "manifest.json"}) {
    EXPECT_EQ(ReadFileBytes(dir / "map" / f), ReadFileBytes(dir / "map2" / f)) << f;
  }
  // PCL's and OctoMap's own tools open the outputs.
  const auto ply =
      testing::RunCommand("/usr/bin/pcl_pcd2ply -format 0 " + (dir / "map/cloud.pcd").string() +
                          " " + (dir / "map/cloud.ply").string());
  EXPECT_EQ(ply.exit_code, 0) << ply.output;
  EXPECT_NE(ReadFileText(dir / "map/cloud.ply").find("element vertex " + std::to_string(s.points)),
            std::string::npos);
  const auto bt =
      testing::RunCommand("/usr/bin/convert_octree " + (dir / "map/octomap.bt").string() + " " +
                          (dir / "map/check.ot").string());
  EXPECT_EQ(bt.exit_code, 0) << bt.output;
  EXPECT_NE(bt.output.find("Reading binary octree type OcTree"), std::string::npos) << bt.output;
  const auto ot =
      testing::RunCommand("/usr/bin/convert_octree " + (dir / "map/octomap.ot").string() + " " +
                          (dir / "map/check2.ot").string());
  EXPECT_NE(ot.output.find("ColorOcTree"), std::string::npos) << ot.output;
}

TEST(CloudFuse, MissingNodeCloudFailsWithoutOutput) {
  STRATA_DATA_OR_SKIP(data, "tum_fr3_cabinet_kf");
  const fs::path dir = testing::ScratchDir();
  rgbd_testing::MakeTumStyleLog(data, dir / "log", "", 3);
  extract::Options eo;
  eo.log = dir / "log";
  eo.out = dir / "extract";
  eo.progress = false;
  extract::Run(eo);
  match::visual::Options mo;
  mo.features = dir / "extract";
  mo.out = dir / "graph";
  mo.progress = false;
  mo.icp = false;
  match::visual::Run(mo);
  fs::remove(dir / "extract/clouds/000002.ncl");
  const auto r =
      testing::RunCommand(testing::ToolPath("cloudfuse").string() + " " + (dir / "graph").string() +
                          " " + (dir / "extract").string() + " --out " + (dir / "map").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("000002.ncl"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "map/manifest.json"));
}

TEST(CloudFuse, PoseAtInterpolatesAndRefusesGaps) {
  trajectory::Trajectory t;
  Eigen::Isometry3d a = Eigen::Isometry3d::Identity(), b = Eigen::Isometry3d::Identity();
  b.translation() = Eigen::Vector3d(1, 2, 0);
  b.linear() = Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  t.push_back({10.0, a});
  t.push_back({10.2, b});
  Eigen::Isometry3d p;
  ASSERT_TRUE(PoseAt(t, 10.05, 0.25, &p));
  EXPECT_NEAR((p.translation() - Eigen::Vector3d(0.25, 0.5, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR(Eigen::AngleAxisd(p.linear()).angle(), 0.25, 1e-12);
  ASSERT_TRUE(PoseAt(t, 10.2, 0.0, &p));  // an exact stamp gives the pose itself
  EXPECT_TRUE(p.isApprox(b, 0));
  EXPECT_TRUE(PoseAt(t, 10.3, 0.15, &p));  // past the end, within the gap: the end pose
  EXPECT_TRUE(p.isApprox(b, 0));
  EXPECT_FALSE(PoseAt(t, 10.5, 0.25, &p));  // too far past the end
  EXPECT_FALSE(PoseAt(t, 9.7, 0.25, &p));   // too far before the start
  EXPECT_FALSE(PoseAt(t, 10.1, 0.05, &p));  // neighbours 0.1 s away, gap 0.05 s
}

// A TUM trajectory of the base with a pose at each keyframe's stamp fuses exactly the same
// cloud as an SE(3) graph holding those poses; keyframes far from any pose are left out and
// counted, and a trajectory that places none fails without output.
TEST(CloudFuse, TrajectoryInputPlacesKeyframesByStamp) {
  STRATA_DATA_OR_SKIP(data, "tum_fr3_cabinet_kf");
  const fs::path dir = testing::ScratchDir();
  rgbd_testing::MakeTumStyleLog(data, dir / "log", "", 3);
  extract::Options eo;
  eo.log = dir / "log";
  eo.out = dir / "extract";
  eo.progress = false;
  extract::Run(eo);
  posegraph::Graph g;
  g.dimension = posegraph::Dimension::kSE3;
  trajectory::Trajectory t;
  for (int64_t id = 0; id < 3; ++id) {
    const auto c = features::ReadNodeCloud(dir / "extract" / features::NodeCloudPath(id));
    posegraph::Node n;
    n.id = id;
    n.stamp = c.stamp;
    n.pose3.translation() = Eigen::Vector3d(0.1 * id, -0.05 * id, 0);
    n.pose3.linear() = Eigen::AngleAxisd(0.1 * id, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    g.nodes.push_back(n);
    t.push_back({c.stamp, n.pose3});
  }
  Manifest gm;
  gm.tool = "cloudfuse_test";
  posegraph::WriteGraphFolder(dir / "graph", g, gm);
  trajectory::WriteTum(dir / "base.tum", t);
  Options o;
  o.graph = dir / "graph";
  o.features = dir / "extract";
  o.out = dir / "from_graph";
  o.progress = false;
  o.octomap = false;
  const Summary sg = cloudfuse::Run(o);
  o.graph = dir / "base.tum";
  o.out = dir / "from_trajectory";
  const Summary st = cloudfuse::Run(o);
  EXPECT_EQ(st.nodes, 3u);
  EXPECT_EQ(st.unplaced, 0u);
  EXPECT_EQ(st.points, sg.points);
  EXPECT_EQ(ReadFileBytes(dir / "from_graph/cloud.pcd"),
            ReadFileBytes(dir / "from_trajectory/cloud.pcd"));
  // Only the first keyframe's stamp is covered.
  trajectory::WriteTum(dir / "short.tum", {t.front()});
  o.graph = dir / "short.tum";
  o.out = dir / "short";
  o.max_pose_gap_s = 1e-3;
  const Summary ss = cloudfuse::Run(o);
  EXPECT_EQ(ss.nodes, 1u);
  EXPECT_EQ(ss.unplaced, 2u);
  EXPECT_EQ(ReadJsonFile(dir / "short/manifest.json")["unplaced"], 2);
  // None covered: an error naming the trajectory, nothing written.
  trajectory::WriteTum(dir / "far.tum", {{t.back().stamp + 100, t.back().pose}});
  o.graph = dir / "far.tum";
  o.out = dir / "far";
  const std::string message = testing::ErrorMessage([&] { cloudfuse::Run(o); });
  EXPECT_NE(message.find("far.tum"), std::string::npos) << message;
  EXPECT_NE(message.find("3 outside the trajectory"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(dir / "far/manifest.json"));
}

// The floor as a plane (floor_plane): 10 real cabinet keyframes fused along the mocap
// trajectory, once as it is and once with the whole map tilted by 3° (what a pitch drift of an
// RGB-D-only trajectory does to its floor). The plane labels the same share of ground in both
// and measures the tilt; a floor height loses most of the tilted floor to obstacles.
TEST(CloudFuse, FloorPlaneLabelsATiltedFloor) {
  STRATA_DATA_OR_SKIP(data, "tum_fr3_cabinet_kf");
  const fs::path dir = testing::ScratchDir();
  rgbd_testing::MakeTumStyleLog(data, dir / "log", "", 10);
  extract::Options eo;
  eo.log = dir / "log";
  eo.out = dir / "extract";
  eo.progress = false;
  extract::Run(eo);
  const auto truth = trajectory::ReadTum(data / "groundtruth.txt");
  const Eigen::Isometry3d tilt(Eigen::AngleAxisd(3.0 * M_PI / 180.0, Eigen::Vector3d::UnitX()));
  trajectory::Trajectory level, tilted;
  for (size_t k = 0; k < 10; ++k) {
    level.push_back(truth.at(k));
    tilted.push_back({truth.at(k).stamp, tilt * truth.at(k).pose});
  }
  trajectory::WriteTum(dir / "level.tum", level);
  trajectory::WriteTum(dir / "tilted.tum", tilted);
  Options o;
  o.features = dir / "extract";
  o.progress = false;
  o.octomap = false;
  auto run = [&](const char* poses, bool plane) {
    o.graph = dir / poses;
    o.floor_plane = plane;
    o.out = dir / (std::string(poses) + (plane ? ".plane" : ".height"));
    const Summary s = cloudfuse::Run(o);
    std::printf("%s, floor %s: %zu of %zu points ground, floor %.3f m, tilt %.2f deg\n", poses,
                plane ? "plane" : "height", s.ground, s.points, s.floor_height_m, s.floor_tilt_deg);
    return s;
  };
  const Summary level_plane = run("level.tum", true);
  const Summary tilted_plane = run("tilted.tum", true);
  const Summary tilted_height = run("tilted.tum", false);
  // Measured: 0.508 ground, tilt 1.44° (the mocap z against the Kinect's floor); tilted 0.507,
  // 4.48°; the height on the tilted map 0.069.
  const double share = static_cast<double>(level_plane.ground) / level_plane.points;
  EXPECT_GT(share, 0.45);
  EXPECT_LT(level_plane.floor_tilt_deg, 2.5);
  EXPECT_NEAR(tilted_plane.floor_tilt_deg - level_plane.floor_tilt_deg, 3.0, 0.3);
  EXPECT_NEAR(static_cast<double>(tilted_plane.ground) / tilted_plane.points, share, 0.02);
  EXPECT_LT(static_cast<double>(tilted_height.ground) / tilted_height.points, 0.6 * share);
  EXPECT_EQ(ReadJsonFile(dir / "tilted.tum.plane/manifest.json")["options"]["floor_plane"], true);
}

}  // namespace
}  // namespace strata::cloudfuse
