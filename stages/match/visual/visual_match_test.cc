#include "stages/match/visual/visual_match.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "common/manifest.h"
#include "core/visual/rigid.h"
#include "formats/trajectory/tum.h"
#include "stages/extract/extract.h"
#include "stages/extract/rgbd_testing.h"
#include "tests/support/testing.h"

namespace strata::match::visual {
namespace {
namespace fs = std::filesystem;

// ATE RMSE after the least-squares SE(3) alignment of the estimate onto the truth (by stamp).
double AteRmse(const posegraph::Graph& g, const trajectory::Trajectory& truth) {
  std::map<double, Eigen::Vector3d> by_stamp;
  for (const auto& p : truth) by_stamp[p.stamp] = p.pose.translation();
  std::vector<Eigen::Vector3d> est, gt;
  for (const auto& n : g.nodes) {
    auto it = by_stamp.lower_bound(*n.stamp - 1e-4);
    if (it == by_stamp.end() || std::abs(it->first - *n.stamp) > 1e-4) continue;
    est.push_back(n.pose3.translation());
    gt.push_back(it->second);
  }
  const auto align = strata::visual::FitRigid(est, gt);
  if (!align) return 1e9;
  double sum = 0;
  for (size_t i = 0; i < est.size(); ++i) sum += (gt[i] - *align * est[i]).squaredNorm();
  return std::sqrt(sum / est.size());
}

struct Pipeline {
  features::FeatureFile features;
  Result match;
};

Pipeline RunFrontEnd(const fs::path& data, const std::string& gt, int frames, const fs::path& dir,
                     const Options& options) {
  rgbd_testing::MakeTumStyleLog(data, dir / "log", gt, frames);
  extract::Options eo;
  eo.log = dir / "log";
  eo.out = dir / "extract";
  eo.progress = false;
  extract::Run(eo);
  Options mo = options;
  mo.features = dir / "extract";
  mo.out = dir / "graph";
  mo.progress = false;
  Pipeline p;
  p.match = Run(mo);
  p.features = features::ReadFeatures(dir / "extract/features.feat");
  return p;
}

// The RGB-D pipeline on the cabinet exactly as pipelines/rgbd.mk runs it, every stage with its
// default options: strata-import tum, extract, match --sensor visual, loopclose --sensor visual,
// optimize (with rgbd.mk's VISUAL_OPTIMIZE_OPTS default, --robust dcs); ATE of the optimised
// trajectory against the motion-capture truth (issue 5: <= 3 cm).
TEST(VisualMatch, CabinetPipelineDefaultsAte) {
  STRATA_DATA_OR_SKIP(data, "tum_fr3_cabinet_kf");
  const fs::path dir = testing::ScratchDir();
  auto run = [&](const std::string& tool, const std::string& args) {
    const std::string cmd = testing::ToolPath(tool).string() + " " + args;
    const auto r = testing::RunCommand(cmd);
    ASSERT_EQ(r.exit_code, 0) << cmd << "\n" << r.output;
  };
  const std::string d = dir.string() + "/";
  run("import", "tum " + data.string() + " --out " + d + "log");
  run("extract", d + "log --out " + d + "extract");
  run("match", d + "extract --sensor visual --out " + d + "vmatch");
  run("loopclose", d + "vmatch " + d + "extract --sensor visual --out " + d + "vloopclose");
  run("optimize", d + "vloopclose --robust dcs --out " + d + "voptimize");  // rgbd.mk's default
  run("eval", "ate " + d + "voptimize/trajectory.tum " + (data / "groundtruth.txt").string() +
                  " --out " + d + "ate");
  if (HasFatalFailure()) return;
  const Json ate = ReadJsonFile(dir / "ate/metrics.json");
  const Json pairs = ReadJsonFile(dir / "vmatch/pairs.json");
  const Json loops = ReadJsonFile(dir / "vloopclose/loops.json");
  const auto truth = trajectory::ReadTum(data / "groundtruth.txt");
  const double front_end = AteRmse(posegraph::ReadGraphFolder(dir / "vmatch"), truth);
  const double rmse = ate.at("translation_m").at("rmse").get<double>();
  std::printf(
      "cabinet pipeline: %zu pair reports, %zu lost, %d loops accepted; ATE front end %.4f "
      "m, optimised %.4f m (%d poses)\n",
      pairs.at("pairs").size(), static_cast<int>(pairs.at("lost").size()),
      loops.at("accepted").get<int>(), front_end, rmse, ate.at("matched").get<int>());
  EXPECT_EQ(ate.at("matched").get<int>(), 29);
  EXPECT_LE(rmse, 0.03);
  // The map frame is z up (floor of keyframe 0): the camera path stays within a band in z
  // (the true path spans 0.22 m in height over 4.6 m).
  const auto est = trajectory::ReadTum(dir / "voptimize/trajectory.tum");
  double zmin = 1e9, zmax = -1e9;
  for (const auto& p : est) {
    zmin = std::min(zmin, p.pose.translation().z());
    zmax = std::max(zmax, p.pose.translation().z());
  }
  std::printf("cabinet pipeline: camera height in the map %.3f..%.3f m\n", zmin, zmax);
  EXPECT_GT(zmin, 0.2);
  EXPECT_LT(zmax - zmin, 0.5);
}

TEST(VisualMatch, IclRelativePoseErrors) {
  STRATA_DATA_OR_SKIP(data, "icl_livingroom1_micro");
  const fs::path dir = testing::ScratchDir();
  Options options;
  const Pipeline p = RunFrontEnd(data, "groundtruth_frames00000-00004.txt", 10, dir, options);
  const auto truth = trajectory::ReadTum(data / "groundtruth_frames00000-00004.txt");
  ASSERT_EQ(truth.size(), 5u);
  const posegraph::Graph graph = posegraph::ReadGraphFolder(dir / "graph");
  ASSERT_EQ(graph.nodes.size(), 10u);
  EXPECT_TRUE(p.match.lost.empty());
  double worst_t = 0, worst_r = 0;
  for (int i = 0; i + 1 < 5; ++i) {
    const Eigen::Isometry3d est = graph.nodes[i].pose3.inverse() * graph.nodes[i + 1].pose3;
    const Eigen::Isometry3d gt = truth[i].pose.inverse() * truth[i + 1].pose;
    const Eigen::Isometry3d err = gt.inverse() * est;
    worst_t = std::max(worst_t, err.translation().norm());
    worst_r = std::max(worst_r, Eigen::AngleAxisd(err.rotation()).angle());
  }
  const Eigen::Isometry3d est04 = graph.nodes[0].pose3.inverse() * graph.nodes[4].pose3;
  const Eigen::Isometry3d gt04 = truth[0].pose.inverse() * truth[4].pose;
  const double drift = (gt04.inverse() * est04).translation().norm();
  std::printf("icl: relative pose error frames 0-4: worst %.4f m, %.4f rad; 0->4 %.4f m\n", worst_t,
              worst_r, drift);
  EXPECT_LT(worst_t, 0.01);
  EXPECT_LT(worst_r, 0.01);
  EXPECT_LT(drift, 0.02);
}

TEST(VisualMatch, TrackingLossIsReportedNotFatal) {
  STRATA_DATA_OR_SKIP(data, "tum_fr3_cabinet_kf");
  // Keyframes 0-2 of the cabinet, then keyframe 3 replaced by keyframe 0's features moved far
  // away in the descriptor space (all bits flipped): nothing can match it.
  const fs::path dir = testing::ScratchDir();
  rgbd_testing::MakeTumStyleLog(data, dir / "log", "", 4);
  extract::Options eo;
  eo.log = dir / "log";
  eo.out = dir / "extract";
  eo.progress = false;
  extract::Run(eo);
  features::FeatureFile f = features::ReadFeatures(dir / "extract/features.feat");
  for (auto& d : f.keyframes[3].descriptors) {
    for (auto& b : d) b = static_cast<uint8_t>(~b);
  }
  Options options;
  options.progress = false;
  const Result r = MatchKeyframes(f, Eigen::Isometry3d::Identity(), options);
  ASSERT_EQ(r.lost, std::vector<int64_t>{3});
  ASSERT_EQ(r.graph.nodes.size(), 4u);
  const auto& last = r.graph.edges.back();
  EXPECT_EQ(last.kind, posegraph::EdgeKind::kOdometry);
  EXPECT_EQ(last.from, 2);
  EXPECT_NEAR(last.information3(0, 0), 4.0, 1e-9);  // sigma 0.5 m
  EXPECT_NE(r.pairs.back().reason.find("tracking lost"), std::string::npos);
}

}  // namespace
}  // namespace strata::match::visual
