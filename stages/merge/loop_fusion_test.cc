// The laser's check of a loop (loop_fusion.h) on scans simulated in the corridor loop world of
// tests/support/test_world.h: a true loop (the second lap's scan against the first lap's
// place) agrees, and the same loop shifted by 1.5 m across the corridor contradicts (its walls
// fall in the free space the older scans saw).
#include "stages/merge/loop_fusion.h"

#include <gtest/gtest.h>

#include "tests/support/test_world.h"

namespace strata::merge {
namespace {
namespace tw = scan_matching::testworld;

TEST(LoopFusion, LaserAgreesWithTrueLoopsAndContradictsFalseOnes) {
  const tw::World world = tw::LoopWorld();
  const log::LaserCalibration laser = tw::Laser();
  const std::vector<Pose2> truth = tw::LoopTrajectory(2, 0.25);
  posegraph::Graph g;
  std::vector<log::LaserScan> scans;
  for (size_t k = 0; k < truth.size(); ++k) {
    posegraph::Node n;
    n.id = static_cast<int64_t>(k);
    n.stamp = 0.1 * k;
    n.pose2 = truth[k];
    g.nodes.push_back(n);
    log::LaserScan s;
    s.stamp = 0.1 * k;
    s.ranges = tw::Simulate(world, laser, truth[k]);
    scans.push_back(s);
  }
  const LoopCheckOptions options;
  const LaserEvidence evidence(g, laser, scans, options);
  const size_t lap = truth.size() / 2;
  const int64_t a = 30, b = static_cast<int64_t>(lap) + 30;  // the same place, a lap apart
  const Pose2 a_from_b = Between(truth[a], truth[b]);
  const CrossCheck right = evidence.Check(a, b, a_from_b);
  EXPECT_EQ(right.verdict, Verdict::kAgrees) << right.detail;
  EXPECT_GT(right.hit_ratio, 0.9) << right.detail;
  EXPECT_LT(right.correction_m, 0.02) << right.detail;

  const CrossCheck across = evidence.Check(a, b, Pose2{0, 1.5, 0} * a_from_b);
  EXPECT_EQ(across.verdict, Verdict::kContradicts) << across.detail;
  EXPECT_GT(across.free_share, options.max_free_share) << across.detail;
}

}  // namespace
}  // namespace strata::merge
