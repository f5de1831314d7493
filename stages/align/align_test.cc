// The global search and the verification by agreement on synthetic data, and strata-align's
// refusals of bad input (no output left behind).
#include "stages/align/align.h"

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include "common/manifest.h"
#include "core/scan_matching/consensus.h"
#include "core/scan_matching/global_search.h"
#include "core/scan_matching/likelihood_field.h"
#include "formats/posegraph/posegraph.h"
#include "tests/support/testing.h"

namespace strata::align {
namespace {
namespace sm = scan_matching;
namespace fs = std::filesystem;

// Points every 2 cm along the walls of an L-shaped 14 m x 10 m floor with three boxes.
sm::Points FloorPoints() {
  const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> walls = {
      {{0, 0}, {14, 0}},  {{14, 0}, {14, 4}},     {{14, 4}, {6, 4}},  {{6, 4}, {6, 10}},
      {{6, 10}, {0, 10}}, {{0, 10}, {0, 0}},      {{2, 2}, {3, 2}},   {{3, 2}, {3, 2.6}},
      {{9, 1}, {9.4, 1}}, {{9.4, 1}, {9.4, 2.5}}, {{1, 7}, {2.5, 7}}, {{2.5, 7}, {2.5, 7.3}}};
  sm::Points p;
  for (const auto& [a, b] : walls) {
    const int n = static_cast<int>(std::ceil((b - a).norm() / 0.02));
    for (int k = 0; k <= n; ++k) p.push_back(a + (b - a) * (double(k) / n));
  }
  return p;
}

TEST(GlobalMatch, FindsASubmapAnywhereAtAnyHeading) {
  const sm::Points map_points = FloorPoints();
  const sm::LikelihoodField field(map_points, 0.05, 0.05, 1.0);
  const sm::MultiResolutionField stack(field, 7);
  // The part of the floor within 4 m of (11, 2) (the east wing and its box), seen from an anchor
  // there at heading 2.4 rad.
  const Pose2 map_from_anchor{11.0, 2.0, 2.4};
  sm::Points submap;
  for (const auto& p : map_points) {
    if ((p - map_from_anchor.translation()).norm() < 4.0) {
      submap.push_back(map_from_anchor.Inverse() * p);
    }
  }
  submap = sm::VoxelFilter(submap, 0.1);
  const sm::MatchResult m = sm::GlobalMatch(stack, submap, 0.5, 0.0);
  ASSERT_TRUE(m.found);
  EXPECT_NEAR(m.pose.x, map_from_anchor.x, 0.06);
  EXPECT_NEAR(m.pose.y, map_from_anchor.y, 0.06);
  EXPECT_NEAR(NormalizeAngle(m.pose.yaw - map_from_anchor.yaw), 0.0, 0.02);
  EXPECT_GT(m.score, 0.8);
}

TEST(Consensus, AgreeingHypothesesOutvoteAConsistentPairOfOutliers) {
  const Pose2 truth{3.0, -2.0, 1.0};  // map_from_session
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.02);
  std::vector<sm::PlacementHypothesis> h;
  for (int k = 0; k < 6; ++k) {
    sm::PlacementHypothesis p;
    p.session_from_anchor = {2.0 * k, std::sin(k), 0.3 * k};
    const Pose2 exact = truth * p.session_from_anchor;
    p.map_from_anchor = {exact.x + noise(rng), exact.y + noise(rng), exact.yaw + 0.1 * noise(rng)};
    p.information = Eigen::Vector3d(2500, 2500, 250000).asDiagonal();
    p.score = 0.8;
    h.push_back(p);
  }
  // Two outliers placing their anchors by another transform (a symmetric place), one unrelated.
  const Pose2 wrong{-5.0, 4.0, -2.0};
  for (int k = 0; k < 3; ++k) {
    sm::PlacementHypothesis p;
    p.session_from_anchor = {1.0 + k, 1.0, 0.0};
    p.map_from_anchor = (k < 2 ? wrong : Pose2{20, 20, 0}) * p.session_from_anchor;
    p.score = 0.95;
    h.push_back(p);
  }
  const sm::Consensus c = sm::FindConsensus(h, sm::ConsensusOptions{});
  ASSERT_EQ(c.support, (std::vector<int>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(c.rival.size(), 2u);
  EXPECT_NEAR(c.fit.map_from_session.x, truth.x, 0.03);
  EXPECT_NEAR(c.fit.map_from_session.y, truth.y, 0.03);
  EXPECT_NEAR(NormalizeAngle(c.fit.map_from_session.yaw - truth.yaw), 0.0, 0.005);
  // The covariance: positive definite, about the hypotheses' own over their number.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(c.fit.covariance);
  EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
  EXPECT_LT(c.fit.covariance(0, 0), 1.0 / 2500.0);
}

class AlignInput : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(::strata::testing::ProcessScratchDir("align_input"));
    const fs::path world = ::strata::testing::SourceDir() / "examples/ward.json";
    for (const auto& [name, seconds] : {std::pair{"short", 4}, std::pair{"long", 6}}) {
      const fs::path d = *dir_ / name;
      const auto sim = ::strata::testing::RunCommand(
          ::strata::testing::ShellQuoted(::strata::testing::ToolPath("sim")) + " " +
          ::strata::testing::ShellQuoted(world) + " --no-rgbd --max-duration " +
          std::to_string(seconds) + " --out " + ::strata::testing::ShellQuoted(d / "log"));
      ASSERT_EQ(sim.exit_code, 0) << sim.output;
      const auto match = ::strata::testing::RunCommand(
          ::strata::testing::ShellQuoted(::strata::testing::ToolPath("match")) + " " +
          ::strata::testing::ShellQuoted(d / "log") + " --sensor laser --out " +
          ::strata::testing::ShellQuoted(d / "graph"));
      ASSERT_EQ(match.exit_code, 0) << match.output;
    }
  }
  static fs::path* dir_;
};
fs::path* AlignInput::dir_ = nullptr;

TEST_F(AlignInput, AGraphOfAnotherLogIsRefusedAndNothingIsWritten) {
  const fs::path out = ::strata::testing::ScratchDir() / "out";
  Options o;
  o.sessions = {{*dir_ / "long/log", *dir_ / "long/graph"},
                {*dir_ / "short/log", *dir_ / "long/graph"}};
  o.out = out;
  const std::string message =
      ::strata::testing::ErrorMessage([&] { align::Run(o, "strata-align"); });
  EXPECT_NE(message.find("long/graph/manifest.json: node"), std::string::npos) << message;
  EXPECT_NE(message.find("is not a scan index of"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(AlignInput, AMissingLogIsNamedByTheToolWithExitCode1) {
  const fs::path out = ::strata::testing::ScratchDir() / "out";
  const auto r = ::strata::testing::RunCommand(
      ::strata::testing::ShellQuoted(::strata::testing::ToolPath("align")) + " --session " +
      ::strata::testing::ShellQuoted(*dir_ / "short/log") + " " +
      ::strata::testing::ShellQuoted(*dir_ / "short/graph") + " --session " +
      ::strata::testing::ShellQuoted(*dir_ / "nowhere") + " " +
      ::strata::testing::ShellQuoted(*dir_ / "short/graph") + " --out " +
      ::strata::testing::ShellQuoted(out));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("nowhere"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out / "manifest.json"));
}

TEST_F(AlignInput, AnOddSessionArgumentIsAUsageError) {
  const auto r = ::strata::testing::RunCommand(
      ::strata::testing::ShellQuoted(::strata::testing::ToolPath("align")) + " --session " +
      ::strata::testing::ShellQuoted(*dir_ / "short/log") + " --out " +
      ::strata::testing::ShellQuoted(::strata::testing::ScratchDir() / "out"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
}

TEST_F(AlignInput, OneSessionIsItsOwnJointGraph) {
  const fs::path out = ::strata::testing::ScratchDir() / "out";
  Options o;
  o.sessions = {{*dir_ / "long/log", *dir_ / "long/graph"}};
  o.out = out;
  const Result r = align::Run(o, "strata-align");
  ASSERT_EQ(r.sessions.size(), 1u);
  EXPECT_TRUE(r.sessions[0].aligned);
  const posegraph::Graph in = posegraph::ReadGraphFolder(*dir_ / "long/graph");
  const posegraph::Graph joint = posegraph::ReadGraphFolder(out);
  ASSERT_EQ(joint.nodes.size(), in.nodes.size());
  EXPECT_EQ(joint.edges.size(), in.edges.size());
  for (size_t k = 0; k < in.nodes.size(); ++k) {
    EXPECT_EQ(joint.nodes[k].id, in.nodes[k].id);
    EXPECT_EQ(joint.nodes[k].pose2.x, in.nodes[k].pose2.x);
  }
  const Manifest m = ReadManifest(out, posegraph::kFormat, {posegraph::kVersion});
  EXPECT_EQ(m.File(kAuditRole, out / "manifest.json").path, kAuditFileName);
}

}  // namespace
}  // namespace strata::align
