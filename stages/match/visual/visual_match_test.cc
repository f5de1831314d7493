#include "stages/match/visual/visual_match.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <tuple>

#include "common/manifest.h"
#include "core/posegraph_solver/costs.h"
#include "core/visual/rigid.h"
#include "formats/trajectory/tum.h"
#include "stages/extract/extract.h"
#include "tests/support/rgbd_testing.h"
#include "tests/support/test_poses.h"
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

// The first `frames` frames of a TUM-style folder as dir/log, extracted into dir/extract.
void ExtractTum(const fs::path& data, const std::string& gt, int frames, const fs::path& dir,
                int orb_features = extract::Options().orb_features) {
  rgbd_testing::MakeTumStyleLog(data, dir / "log", gt, frames);
  extract::Options eo;
  eo.log = dir / "log";
  eo.out = dir / "extract";
  eo.progress = false;
  eo.orb_features = orb_features;
  extract::Run(eo);
}

Pipeline RunFrontEnd(const fs::path& data, const std::string& gt, int frames, const fs::path& dir,
                     const Options& options) {
  ExtractTum(data, gt, frames, dir);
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
      pairs.at("pairs").size(), pairs.at("lost").size(), loops.at("accepted").get<int>(), front_end,
      rmse, ate.at("matched").get<int>());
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
  ExtractTum(data, "", 4, dir);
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

// A camera mounted off the base (a non-identity base_from_camera): the visual edges are moved to
// the base frame, measurement and information both, so an error of the same motion costs the
// same χ² in either frame. Exact synthetic pair: 80 points seen by two cameras 0.12 m and 0.06 rad
// apart, matched by identical descriptors; the node poses are then moved off the measurement and
// the edge's χ² compared (a translation error: equal to 1e-9; with a rotation error too: to first
// order). With the camera-frame information kept on the base edge (the bug) the χ² differ by
// more than 30 %.
TEST(VisualMatch, BaseFrameEdgesKeepTheChi2OfTheCameraFrame) {
  strata::visual::SplitMix64 rng(5);
  auto uniform = [&](double a, double b) {
    return a + (b - a) * static_cast<double>(rng.Next() >> 11) / 9007199254740992.0;
  };
  const auto pose = strata::visual::test::MakePose;
  const Eigen::Isometry3d from_from_to = pose(0.02, -0.06, 0.03, 0.12, -0.03, 0.05);
  features::FeatureFile f;
  for (int k = 0; k < 2; ++k) {
    features::Keyframe kf;
    kf.node_id = k;
    kf.stamp = k;
    f.keyframes.push_back(kf);
  }
  for (int i = 0; i < 80; ++i) {
    const Eigen::Vector3d p(uniform(-1, 1), uniform(-0.8, 0.8), uniform(1, 3.5));
    strata::visual::Descriptor d;
    for (auto& b : d) b = static_cast<uint8_t>(rng.Next());
    const Eigen::Vector3d q = from_from_to.inverse() * p;
    int k = 0;
    for (const Eigen::Vector3d& x : {p, q}) {
      features::Keyframe& kf = f.keyframes[k++];
      kf.keypoints.push_back({});
      kf.descriptors.push_back(d);
      kf.valid.push_back(1);
      kf.points.push_back(x.cast<float>());
    }
  }
  Options options;
  options.progress = false;
  options.icp = false;
  // An optical frame (z forward) on a base (x forward, z up), 0.9 m up and off the axis, tilted.
  Eigen::Isometry3d base_from_camera = Eigen::Isometry3d::Identity();
  base_from_camera.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  base_from_camera = pose(0.05, 0.1, -0.2, 0.25, -0.1, 0.9) * base_from_camera;
  const Result cam = MatchKeyframes(f, Eigen::Isometry3d::Identity(), options);
  const Result base = MatchKeyframes(f, base_from_camera, options);
  ASSERT_EQ(cam.graph.edges.size(), 1u);
  ASSERT_EQ(base.graph.edges.size(), 1u);
  const posegraph::Edge& ec = cam.graph.edges[0];
  const posegraph::Edge& eb = base.graph.edges[0];
  EXPECT_TRUE(ec.measurement3.isApprox(from_from_to, 1e-6));
  EXPECT_TRUE(
      eb.measurement3.isApprox(base_from_camera * from_from_to * base_from_camera.inverse(), 1e-6));
  // Camera poses off the measurement; the base poses of the same motion are C · camera_from_base.
  auto chi2 = [&](const Eigen::Isometry3d& error, const posegraph::Matrix6d& base_information) {
    posegraph::Graph gc = cam.graph, gb = base.graph;
    gc.nodes[0].pose3 = pose(0.1, 0.2, 0.3, 1, 2, 0.5);
    gc.nodes[1].pose3 = gc.nodes[0].pose3 * ec.measurement3 * error;
    for (int k = 0; k < 2; ++k) gb.nodes[k].pose3 = gc.nodes[k].pose3 * base_from_camera.inverse();
    posegraph::Edge e = eb;
    e.information3 = base_information;
    return std::make_pair(posegraph_solver::EdgeChi2(gc, ec, gc.nodes[0], gc.nodes[1]),
                          posegraph_solver::EdgeChi2(gb, e, gb.nodes[0], gb.nodes[1]));
  };
  const auto [tc, tb] = chi2(pose(0, 0, 0, 0.004, -0.003, 0.002), eb.information3);
  EXPECT_GT(tc, 1.0);
  EXPECT_NEAR(tb, tc, 1e-9 * tc);
  const auto [rc, rb] = chi2(pose(0.002, -0.001, 0.0015, 0.002, 0.001, -0.003), eb.information3);
  EXPECT_NEAR(rb, rc, 1e-2 * rc);
  // The camera-frame information on the base edge, unconverted, is wrong (its
  // translation block is isotropic, N·I, so a pure translation error would not show it).
  const auto [wc, wb] = chi2(pose(0.002, -0.001, 0.0015, 0.002, 0.001, -0.003), ec.information3);
  std::printf(
      "chi2 camera %.6f base %.6f (translation error); camera %.6f base %.6f, with the "
      "camera-frame information %.6f\n",
      tc, tb, rc, rb, wb);
  EXPECT_GT(std::abs(wb - wc), 0.3 * wc);
}

// `--sensor auto` (the default) picks the visual front end when LOG is a strata-extract folder;
// on the RGB-D log itself it names the extract step rather than failing on a missing sensor.
TEST(VisualMatch, AutoPicksVisualOnKeyframesAndNamesExtractOnTheLog) {
  STRATA_DATA_OR_SKIP(data, "tum_fr3_cabinet_kf");
  const fs::path dir = testing::ScratchDir();
  ExtractTum(data, "", 4, dir, 500);
  const std::string match = testing::ShellQuoted(testing::ToolPath("match"));
  const auto on_keyframes =
      testing::RunCommand(match + " " + testing::ShellQuoted(dir / "extract") + " --no-icp --out " +
                          testing::ShellQuoted(dir / "g"));
  ASSERT_EQ(on_keyframes.exit_code, 0) << on_keyframes.output;
  EXPECT_EQ(ReadManifest(dir / "g", "strata.posegraph", {1}).extra.at("nodes"), 4);
  const auto on_log = testing::RunCommand(match + " " + testing::ShellQuoted(dir / "log") +
                                          " --out " + testing::ShellQuoted(dir / "g2"));
  EXPECT_NE(on_log.exit_code, 0);
  EXPECT_CONTAINS(on_log.output, "the log holds RGB-D frames and no laser scans");
  EXPECT_CONTAINS(on_log.output, "strata-extract LOG --out KEYFRAMES");
  EXPECT_FALSE(fs::exists(dir / "g2" / "manifest.json"));
}

// strata-match reads the extract folder as a stream (features::FeatureStream): the graph and
// pairs are those of MatchKeyframes on the whole file, over more keyframes than one block of
// pairs (8 at one thread) so the window slides; every keyframe is read once, in order.
TEST(VisualMatch, StreamedRunEqualsWholeFile) {
  STRATA_DATA_OR_SKIP(data, "tum_fr3_cabinet_kf");
  const fs::path dir = testing::ScratchDir();
  ExtractTum(data, "", 13, dir, 500);
  Options options;
  options.progress = false;
  options.icp = false;
  options.threads = 1;
  options.features = dir / "extract";
  options.out = dir / "graph";
  const Result streamed = visual::Run(options);
  const features::FeatureFile f = features::ReadFeatures(dir / "extract/features.feat");
  const Result whole = MatchKeyframes(f, Eigen::Isometry3d::Identity(), options);
  ASSERT_EQ(streamed.graph.nodes.size(), 13u);
  // Run moves the nodes into the map frame of the extract manifest: compare the edges, which are
  // relative, and the pairs.
  ASSERT_EQ(streamed.graph.edges.size(), whole.graph.edges.size());
  for (size_t i = 0; i < whole.graph.edges.size(); ++i) {
    const auto &a = streamed.graph.edges[i], &b = whole.graph.edges[i];
    EXPECT_EQ(std::tie(a.from, a.to, a.kind), std::tie(b.from, b.to, b.kind)) << i;
    EXPECT_EQ(a.measurement3.matrix(), b.measurement3.matrix()) << i;
    EXPECT_EQ(a.information3, b.information3) << i;
  }
  ASSERT_EQ(streamed.pairs.size(), whole.pairs.size());
  size_t accepted = 0;
  for (size_t i = 0; i < whole.pairs.size(); ++i) {
    EXPECT_EQ(streamed.pairs[i].reason, whole.pairs[i].reason) << i;
    accepted += whole.pairs[i].accepted;
  }
  EXPECT_GE(accepted, 12u);  // not a vacuous comparison: accepted pairs are compared too
  std::vector<int64_t> read;
  size_t next = 0;
  const KeyframeSource source = [&](features::Keyframe* k) {
    if (next >= f.keyframes.size()) return false;
    *k = f.keyframes[next++];
    read.push_back(k->node_id);
    return true;
  };
  const Result again = MatchKeyframeSource(13, source, Eigen::Isometry3d::Identity(), options);
  EXPECT_EQ(read, (std::vector<int64_t>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12}));
  EXPECT_EQ(again.pairs.size(), whole.pairs.size());
  // A source that ends before the count it declared is an error, not a shorter graph.
  next = 0;
  EXPECT_THROW(MatchKeyframeSource(14, source, Eigen::Isometry3d::Identity(), options), Error);
}

}  // namespace
}  // namespace strata::match::visual
