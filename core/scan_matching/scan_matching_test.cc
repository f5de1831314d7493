#include "core/scan_matching/scan_matching.h"

#include <gtest/gtest.h>

#include <numbers>

namespace strata::scan_matching {
namespace {

struct Segment {
  Eigen::Vector2d a, b;
};

// A 12 m x 8 m room with two boxes: walls as segments.
std::vector<Segment> Room() {
  std::vector<Segment> s = {
      {{0, 0}, {12, 0}}, {{12, 0}, {12, 8}}, {{12, 8}, {0, 8}}, {{0, 8}, {0, 0}}};
  auto box = [&](double x0, double y0, double x1, double y1) {
    s.push_back({{x0, y0}, {x1, y0}});
    s.push_back({{x1, y0}, {x1, y1}});
    s.push_back({{x1, y1}, {x0, y1}});
    s.push_back({{x0, y1}, {x0, y0}});
  };
  box(3, 2, 4, 3.5);
  box(8, 5, 9.5, 6);
  box(6, 1, 6.5, 1.5);
  return s;
}

// A 40 m corridor, 2 m wide, open at both ends (beyond range).
std::vector<Segment> Corridor() { return {{{-20, -1}, {20, -1}}, {{-20, 1}, {20, 1}}}; }

ScanGeometry Geometry() {
  ScanGeometry g;
  g.angle_min_rad = -std::numbers::pi / 2;
  g.angle_increment_rad = std::numbers::pi / 360;
  g.range_min_m = 0.1;
  g.range_max_m = 30;
  return g;
}

std::vector<float> Simulate(const std::vector<Segment>& world, const Pose2& pose) {
  const ScanGeometry g = Geometry();
  std::vector<float> ranges(361, std::numeric_limits<float>::infinity());
  for (int i = 0; i < 361; ++i) {
    const double a = pose.yaw + g.angle_min_rad + g.angle_increment_rad * i;
    const Eigen::Vector2d d(std::cos(a), std::sin(a));
    const Eigen::Vector2d o = pose.translation();
    double best = 1e9;
    for (const Segment& s : world) {
      const Eigen::Vector2d e = s.b - s.a;
      const double den = d.x() * (-e.y()) - d.y() * (-e.x());
      if (std::abs(den) < 1e-12) continue;
      const Eigen::Vector2d w = s.a - o;
      const double t = (w.x() * (-e.y()) - w.y() * (-e.x())) / den;
      const double u = (d.x() * w.y() - d.y() * w.x()) / den;
      if (t > 0 && u >= 0 && u <= 1) best = std::min(best, t);
    }
    if (best < g.range_max_m) ranges[i] = static_cast<float>(best);
  }
  return ranges;
}

LikelihoodField FieldFrom(const std::vector<Segment>& world, const std::vector<Pose2>& poses,
                          double range_m = 30) {
  std::vector<Points> scans;
  for (const Pose2& p : poses) {
    scans.push_back(Transform(p, ScanToPoints(Simulate(world, p), Geometry(), range_m)));
  }
  return LikelihoodField(scans, 0.05, 0.05, 1.0, 0.5);
}

TEST(ScanMatching, BruteForceAndRefineRecoverTheTruePose) {
  const auto world = Room();
  const LikelihoodField field = FieldFrom(world, {{2, 5, 0.1}, {10, 3, 2.0}});
  const Pose2 truth{6.0, 4.0, 0.3};
  const Points scan = VoxelFilter(ScanToPoints(Simulate(world, truth), Geometry(), 30), 0.05);
  const Pose2 initial{6.17, 3.88, 0.36};
  const MatchResult coarse = BruteForceMatch(field, scan, initial, {0.3, 0.1, 0.005});
  ASSERT_TRUE(coarse.found);
  EXPECT_NEAR(coarse.pose.x, truth.x, 0.05);
  EXPECT_NEAR(coarse.pose.y, truth.y, 0.05);
  EXPECT_NEAR(coarse.pose.yaw, truth.yaw, 0.01);
  EXPECT_GT(coarse.score, 0.6);
  const RefineResult fine = Refine(field, scan, coarse.pose, coarse.pose, {});
  EXPECT_NEAR(fine.pose.x, truth.x, 0.01);
  EXPECT_NEAR(fine.pose.y, truth.y, 0.01);
  EXPECT_NEAR(fine.pose.yaw, truth.yaw, 0.005);
  EXPECT_FALSE(DetectDegeneracy(fine.hessian, 0.05).degenerate);
  EXPECT_GT(HitRatio(field, scan, fine.pose), 0.8);
}

TEST(ScanMatching, BranchAndBoundEqualsExhaustiveSearch) {
  const auto world = Room();
  const LikelihoodField field = FieldFrom(world, {{2, 5, 0.1}, {10, 3, 2.0}, {6, 6, -1.0}});
  const MultiResolutionField mr(field, 7);
  const Pose2 truth{7.3, 2.6, -0.8};
  const Points scan = VoxelFilter(ScanToPoints(Simulate(world, truth), Geometry(), 30), 0.1);
  const Pose2 center{6.0, 3.5, -0.5};  // 1.6 m and 17 degrees off
  const SearchWindow window{2.0, 0.4, 0.01};
  BranchAndBoundStats stats;
  const MatchResult bb = BranchAndBoundMatch(mr, scan, center, window, 0.3, &stats);
  const MatchResult brute = BruteForceMatch(field, scan, center, window);
  ASSERT_TRUE(bb.found);
  EXPECT_DOUBLE_EQ(bb.score, brute.score);
  EXPECT_DOUBLE_EQ(bb.pose.x, brute.pose.x);
  EXPECT_DOUBLE_EQ(bb.pose.y, brute.pose.y);
  EXPECT_DOUBLE_EQ(bb.pose.yaw, brute.pose.yaw);
  EXPECT_NEAR(bb.pose.x, truth.x, 0.05);
  EXPECT_NEAR(bb.pose.y, truth.y, 0.05);
  EXPECT_NEAR(bb.pose.yaw, truth.yaw, 0.015);
  // The bound prunes: far fewer candidates than the 81 x 81 x 81 exhaustive ones.
  EXPECT_LT(stats.scored_candidates, 81 * 81 * 81 / 20);
  // Nothing above an impossible threshold.
  EXPECT_FALSE(BranchAndBoundMatch(mr, scan, center, window, 0.999).found);
}

TEST(ScanMatching, CorridorIsDegenerateAlongItsAxis) {
  const auto world = Corridor();
  // An 8 m laser (the wheelchair's class of scanner) in a corridor longer than its range.
  const LikelihoodField field = FieldFrom(world, {{-2, 0, 0}, {2, 0, 0}}, 8);
  const Pose2 truth{0.5, 0.1, 0.05};
  const Points scan = ScanToPoints(Simulate(world, truth), Geometry(), 8);
  const RefineResult fine = Refine(field, scan, {0.52, 0.12, 0.055}, {0.52, 0.12, 0.055}, {});
  const Degeneracy d = DetectDegeneracy(fine.hessian, 0.05);
  EXPECT_TRUE(d.degenerate) << d.ratio;
  EXPECT_GT(std::abs(d.weak_axis.x()), 0.99) << fine.hessian;
  EXPECT_NEAR(fine.pose.y, truth.y, 0.01);  // across the corridor it is well constrained
  // The room is not degenerate.
  const auto room = Room();
  const LikelihoodField rf = FieldFrom(room, {{6, 4, 0}});
  const Points rs = ScanToPoints(Simulate(room, {6, 4, 0}), Geometry(), 30);
  EXPECT_FALSE(DetectDegeneracy(Refine(rf, rs, {6, 4, 0}, {6, 4, 0}, {}).hessian, 0.05).degenerate);
}

// The pool's threads change nothing: the field's values, the correlative search's pose and
// score and the fit (pose, curvature, score) are bit for bit those of the sequential code, for 2
// and 3 threads (3 does not divide the 41 rotations or the 19 curvature evaluations evenly).
TEST(ScanMatching, ThreadedFieldSearchAndFitEqualTheSequentialOnes) {
  const auto world = Room();
  std::vector<Points> scans;
  for (const Pose2& p : {Pose2{2, 5, 0.1}, Pose2{10, 3, 2.0}, Pose2{6, 6, -1.0}}) {
    scans.push_back(Transform(p, ScanToPoints(Simulate(world, p), Geometry(), 30)));
  }
  const LikelihoodField field(scans, 0.05, 0.05, 1.0, 0.5);
  const Pose2 truth{6.0, 4.0, 0.3};
  const Points scan = VoxelFilter(ScanToPoints(Simulate(world, truth), Geometry(), 30), 0.05);
  const Pose2 initial{6.17, 3.88, 0.36};
  const SearchWindow window{0.3, 0.1, 0.005};
  const MatchResult coarse = BruteForceMatch(field, scan, initial, window, 1.0, 1.0);
  const RefineResult fine = Refine(field, scan, coarse.pose, coarse.pose, {1.0, 1.0, 20});
  ASSERT_TRUE(coarse.found);
  EXPECT_GT(fine.score, 0.6);
  for (int threads : {2, 3}) {
    WorkerPool pool(threads);
    ASSERT_EQ(pool.threads(), threads);
    const LikelihoodField threaded(scans, 0.05, 0.05, 1.0, 0.5, &pool);
    ASSERT_EQ(threaded.width(), field.width());
    ASSERT_EQ(threaded.height(), field.height());
    EXPECT_TRUE(threaded.values() == field.values()) << threads << " threads";
    const MatchResult c = BruteForceMatch(field, scan, initial, window, 1.0, 1.0, &pool);
    EXPECT_EQ(c.found, coarse.found);
    EXPECT_EQ(c.score, coarse.score);
    EXPECT_EQ(c.pose.x, coarse.pose.x);
    EXPECT_EQ(c.pose.y, coarse.pose.y);
    EXPECT_EQ(c.pose.yaw, coarse.pose.yaw);
    const RefineResult f = Refine(field, scan, coarse.pose, coarse.pose, {1.0, 1.0, 20}, &pool);
    EXPECT_EQ(f.pose.x, fine.pose.x);
    EXPECT_EQ(f.pose.y, fine.pose.y);
    EXPECT_EQ(f.pose.yaw, fine.pose.yaw);
    EXPECT_EQ(f.score, fine.score);
    EXPECT_TRUE(f.hessian == fine.hessian) << f.hessian << "\n" << fine.hessian;
    EXPECT_TRUE(ScoreHessian(field, scan, fine.pose) == fine.hessian);
  }
  // A flat field (no points near the scan): every candidate scores 0 and the first one (the
  // smallest rotation, dy, dx) is kept, whichever thread searched it.
  const LikelihoodField far({Transform(Pose2{500, 500, 0}, scan)}, 0.05, 0.05, 1.0, 0.5);
  const MatchResult flat = BruteForceMatch(far, scan, initial, window);
  WorkerPool pool(2);
  const MatchResult flat2 = BruteForceMatch(far, scan, initial, window, 0.0, 0.0, &pool);
  ASSERT_TRUE(flat.found);
  EXPECT_EQ(flat.score, 0.0);
  EXPECT_EQ(flat2.pose.x, flat.pose.x);
  EXPECT_EQ(flat2.pose.y, flat.pose.y);
  EXPECT_EQ(flat2.pose.yaw, flat.pose.yaw);
  EXPECT_NEAR(flat.pose.yaw, initial.yaw - 0.1, 1e-12);
}

TEST(ScanMatching, InformationRotatesWithTheFrame) {
  Eigen::Matrix3d info = Eigen::Matrix3d::Zero();
  info(0, 0) = 100;  // well known along map x
  info(1, 1) = 1;
  info(2, 2) = 10;
  const Eigen::Matrix3d local = InformationInFrame(info, std::numbers::pi / 2);
  EXPECT_NEAR(local(1, 1), 100, 1e-9);  // map x is the local y of a frame rotated by 90 degrees
  EXPECT_NEAR(local(0, 0), 1, 1e-9);
  EXPECT_NEAR(local(2, 2), 10, 1e-9);
}

}  // namespace
}  // namespace strata::scan_matching
