#include "stages/match/match.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "common/file_io.h"
#include "formats/keyframes/keyframes.h"
#include "tests/support/test_world.h"
#include "tests/support/testing.h"

namespace strata::match {
namespace {
namespace tw = scan_matching::testworld;

using Sim = tw::LaserLog;

Sim Simulate(const tw::World& world, const std::vector<Pose2>& truth, uint32_t seed) {
  return tw::SimulateLaserLog(world, tw::Laser(), truth, tw::NoisyOdometry(truth, seed), 100.0,
                              seed, 0.01);
}

// Error of pose i relative to the first pose (the map frame is the first scan's base frame).
double TranslationError(const Sim& s, const Pose2& estimate, size_t i) {
  const Pose2 t = Between(s.truth[0], s.truth[i]);
  return std::hypot(t.x - estimate.x, t.y - estimate.y);
}

TEST(MatchLaser, FrontEndDriftsFarLessThanOdometry) {
  const Sim s = Simulate(tw::LoopWorld(), tw::LoopTrajectory(1.0, 0.1), 7);
  const LaserResult r = RunLaserFrontEnd(tw::Laser(), s.scans, s.odometry, {});
  ASSERT_EQ(r.scan_poses.size(), s.truth.size());
  double max_fe = 0.0, max_odom = 0.0;
  for (size_t i = 0; i < s.truth.size(); ++i) {
    max_fe = std::max(max_fe, TranslationError(s, r.scan_poses[i], i));
    const Pose2 odom = Between(s.odometry[0].odom_from_base, s.odometry[i].odom_from_base);
    max_odom = std::max(max_odom, TranslationError(s, odom, i));
  }
  EXPECT_GT(max_odom, 1.0);  // the odometry alone is off by metres after a lap
  EXPECT_LT(max_fe, 0.25) << "odometry " << max_odom;
  EXPECT_GT(r.stats.matched, static_cast<int>(0.95 * s.truth.size()));
  // Keyframes: every 0.25 m or 0.2 rad; node ids are scan indices; odometry + scan edges.
  EXPECT_GT(r.stats.keyframes, 150);
  EXPECT_LT(r.stats.keyframes, 400);
  int scan_edges = 0;
  for (const auto& e : r.graph.edges) {
    EXPECT_LT(e.from, e.to);
    if (e.kind == posegraph::EdgeKind::kScan) {
      ++scan_edges;
      EXPECT_GT(e.information2.determinant(), 0.0);
    }
  }
  EXPECT_GT(scan_edges, r.stats.keyframes * 9 / 10);
  posegraph::Validate(r.graph, "front end");
  for (size_t k = 0; k < r.keyframes.size(); ++k) {
    EXPECT_EQ(r.graph.nodes[k].id, r.keyframes[k].scan_index);
    EXPECT_EQ(*r.graph.nodes[k].stamp, s.scans[r.keyframes[k].scan_index].stamp);
  }
}

// The odometry reads 3 % long. The front end measures the scale from the runs of scans it
// fixes in 2D (reported whether or not applied); applied, the odometry edges lose the bias.
TEST(MatchLaser, MeasuresTheOdometryScaleAndCorrectsItWhenAsked) {
  const std::vector<Pose2> truth = tw::LoopTrajectory(1.0, 0.1);
  const std::vector<Pose2> odom = tw::NoisyOdometry(truth, 11, 0.03, 0.03, 0.03, 0.0);
  const Sim s = tw::SimulateLaserLog(tw::LoopWorld(), tw::Laser(), truth, odom, 100.0, 11, 0.01);
  const LaserResult off = RunLaserFrontEnd(tw::Laser(), s.scans, s.odometry, {});
  EXPECT_NEAR(off.stats.odometry_scale, 1.0 / 1.03, 0.003);
  EXPECT_GT(off.stats.odometry_scale_evidence_m, 40.0);  // of the 52 m lap
  LaserOptions o;
  o.calibrate_odometry_scale = true;
  const LaserResult on = RunLaserFrontEnd(tw::Laser(), s.scans, s.odometry, o);
  EXPECT_NEAR(on.stats.odometry_scale, 1.0 / 1.03, 0.003);
  // Odometry edges against the true increments between the same keyframes: the length's bias.
  auto length_bias = [&](const LaserResult& r) {
    double measured = 0.0, true_length = 0.0;
    for (const auto& e : r.graph.edges) {
      if (e.kind != posegraph::EdgeKind::kOdometry) continue;
      const Pose2 t = Between(truth[static_cast<size_t>(e.from)], truth[static_cast<size_t>(e.to)]);
      measured += std::hypot(e.measurement2.x, e.measurement2.y);
      true_length += std::hypot(t.x, t.y);
    }
    return measured / true_length - 1.0;
  };
  EXPECT_NEAR(length_bias(off), 0.03, 0.003);
  EXPECT_NEAR(length_bias(on), 0.0, 0.003);
  // The scans fix the poses either way: the front end's drift does not grow with the correction.
  double max_off = 0.0, max_on = 0.0;
  for (size_t i = 0; i < truth.size(); ++i) {
    max_off = std::max(max_off, TranslationError(s, off.scan_poses[i], i));
    max_on = std::max(max_on, TranslationError(s, on.scan_poses[i], i));
  }
  EXPECT_LT(max_on, std::max(max_off, 0.25));
}

TEST(MatchLaser, CorridorFallsBackToOdometryAlongTheAxis) {
  // A featureless 60 m corridor, 2 m wide; the laser sees 8 m; the odometry overestimates the
  // distance by 5 %. Along the corridor the matcher must keep odometry (it cannot do better),
  // across it the scans hold the robot to the centre.
  tw::World world = {{{-30, -1}, {30, -1}}, {{-30, 1}, {30, 1}}};
  log::LaserCalibration laser = tw::Laser();
  laser.range_max_m = 8.0;
  std::vector<Pose2> truth;
  for (int i = 0; i < 150; ++i) truth.push_back({-10.0 + 0.1 * i, 0.2 * std::sin(0.05 * i), 0.0});
  const std::vector<Pose2> odom = tw::NoisyOdometry(truth, 3, 0.0, 0.0, 0.05, 0.0);
  const Sim s = tw::SimulateLaserLog(world, laser, truth, odom, 0.0, 0, 0.0);
  const LaserResult r = RunLaserFrontEnd(laser, s.scans, s.odometry, {});
  EXPECT_GT(r.stats.degenerate, 100);
  const size_t last = truth.size() - 1;
  const Pose2 t = Between(truth[0], truth[last]);
  const Pose2 o = Between(odom[0], odom[last]);
  EXPECT_NEAR(r.scan_poses[last].x, o.x, 0.02);  // along: odometry's (biased) estimate
  EXPECT_NEAR(r.scan_poses[last].y, t.y, 0.03);  // across: the truth
  // The scan edges carry (almost) no information along the corridor.
  for (const auto& e : r.graph.edges) {
    if (e.kind != posegraph::EdgeKind::kScan) continue;
    EXPECT_LT(e.information2(0, 0), 1e-3 * e.information2(1, 1));
  }
}

TEST(MatchLaser, RunWritesAGraphFolderDeterministically) {
  const auto dir = testing::ScratchDir();
  std::vector<Pose2> truth = tw::LoopTrajectory(0.5, 0.1);
  truth.resize(120);
  const Sim s = Simulate(tw::LoopWorld(), truth, 11);
  tw::WriteLaserLog(dir / "log", s);
  Options options;
  options.log = dir / "log";
  options.out = dir / "a";
  match::Run(options, "strata-match");
  // The same bytes with 2 and 3 worker threads inside each match (search, fit, field).
  for (const char* run : {"b", "c"}) {
    options.out = dir / run;
    options.laser.threads = run[0] == 'b' ? 2 : 3;
    match::Run(options, "strata-match");
    EXPECT_EQ(ReadFileText(dir / "a/manifest.json"), ReadFileText(options.out / "manifest.json"));
    EXPECT_EQ(Sha256OfFile(dir / "a/graph.pgr"), Sha256OfFile(options.out / "graph.pgr"));
    EXPECT_EQ(Sha256OfFile(dir / "a/keyframes.txt"), Sha256OfFile(options.out / "keyframes.txt"));
  }
  options.laser.threads = 1;
  const posegraph::Graph g = posegraph::ReadGraphFolder(dir / "a");
  const std::vector<keyframes::Keyframe> k = keyframes::Read(dir / "a/keyframes.txt");
  ASSERT_EQ(g.nodes.size(), k.size());
  EXPECT_EQ(k.front().scan_index, 0);
  EXPECT_EQ(k.back().scan_index, 119);
  EXPECT_EQ(k.back().stamp, s.scans[119].stamp);

  // Bad input: a missing log, a bad sensor name.
  options.log = dir / "missing";
  options.out = dir / "d";
  EXPECT_THROW(match::Run(options, "strata-match"), Error);
  EXPECT_FALSE(std::filesystem::exists(dir / "d/manifest.json"));
  options.log = dir / "log";
  options.sensor = "sonar";
  EXPECT_THROW(match::Run(options, "strata-match"), UsageError);
}

}  // namespace
}  // namespace strata::match
