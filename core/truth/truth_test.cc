#include "core/truth/truth.h"

#include <gtest/gtest.h>

#include <numbers>

namespace strata::truth {
namespace {

Eigen::Isometry3d Planar(double x, double y, double yaw) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  p.translation() = Eigen::Vector3d(x, y, 0);
  return p;
}

TEST(Truth, PoseAtInterpolatesBetweenNeighboursAndIsEmptyOutside) {
  const trajectory::Trajectory t = {{1.0, Planar(0, 0, 0)}, {2.0, Planar(1, 2, 0.4)}};
  EXPECT_FALSE(PoseAt(t, 0.99));
  EXPECT_FALSE(PoseAt(t, 2.01));
  const Pose2 mid = PlanarPose(*PoseAt(t, 1.25));
  EXPECT_NEAR(mid.x, 0.25, 1e-12);
  EXPECT_NEAR(mid.y, 0.5, 1e-12);
  EXPECT_NEAR(mid.yaw, 0.1, 1e-12);
  EXPECT_NEAR(PlanarPose(*PoseAt(t, 2.0)).yaw, 0.4, 1e-12);
}

// A square loop of 4 m sides driven twice, poses every 0.25 m: the second lap revisits the first
// (16 m of travel back); a pose facing the other way at the same place is no revisit.
TEST(Truth, FindRevisitsOnTwoLapsOfASquare) {
  std::vector<Pose2> poses;
  for (int lap = 0; lap < 2; ++lap) {
    for (int side = 0; side < 4; ++side) {
      for (int k = 0; k < 16; ++k) {
        const double u = 0.25 * k;
        const double yaw = side * std::numbers::pi / 2;
        const Pose2 corner[4] = {{0, 0, 0}, {4, 0, 0}, {4, 4, 0}, {0, 4, 0}};
        poses.push_back({corner[side].x + u * std::cos(yaw), corner[side].y + u * std::sin(yaw),
                         NormalizeAngle(yaw)});
      }
    }
  }
  poses.push_back({1.0, 0.0, std::numbers::pi});  // 129: the start, facing back
  const std::vector<Revisit> r = FindRevisits(poses, {});
  // Lap 2 starts at pose 64, 16 m after pose 0: poses 0..63 are more than 10 m back from
  // 64 + k once travel exceeds 10 m, i.e. every lap-2 pose finds its lap-1 twin.
  ASSERT_EQ(r.size(), 64u);
  for (size_t i = 0; i < r.size(); ++i) {
    EXPECT_EQ(r[i].pose, 64 + i);
    EXPECT_EQ(r[i].earlier, i);
    EXPECT_NEAR(r[i].distance_m, 0.0, 1e-9);
  }
}

}  // namespace
}  // namespace strata::truth
