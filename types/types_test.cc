#include <gtest/gtest.h>

#include "types/pose2.h"

namespace strata {
namespace {

TEST(Pose2, ComposeInverseBetween) {
  const Pose2 a{1.0, 2.0, 0.5};
  const Pose2 b{-0.3, 0.7, -2.9};
  const Pose2 identity = a * a.Inverse();
  EXPECT_NEAR(identity.x, 0.0, 1e-12);
  EXPECT_NEAR(identity.y, 0.0, 1e-12);
  EXPECT_NEAR(identity.yaw, 0.0, 1e-12);
  const Pose2 back = a * Between(a, b);
  EXPECT_NEAR(back.x, b.x, 1e-12);
  EXPECT_NEAR(back.y, b.y, 1e-12);
  EXPECT_NEAR(back.yaw, b.yaw, 1e-12);
  const Eigen::Vector2d p = Pose2{0, 0, std::numbers::pi / 2} * Eigen::Vector2d(1, 0);
  EXPECT_NEAR(p.x(), 0.0, 1e-12);
  EXPECT_NEAR(p.y(), 1.0, 1e-12);
}

TEST(NormalizeAngle, WrapsIntoHalfOpenRange) {
  EXPECT_NEAR(NormalizeAngle(3 * std::numbers::pi), -std::numbers::pi, 1e-12);
  EXPECT_NEAR(NormalizeAngle(-0.25), -0.25, 1e-15);
  EXPECT_NEAR(NormalizeAngle(7.0), 7.0 - 2 * std::numbers::pi, 1e-12);
}

}  // namespace
}  // namespace strata
