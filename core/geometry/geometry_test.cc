#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/geometry/odometry.h"

namespace strata::geometry {
namespace {

TEST(Odometry, InterpolatesOnTheCircleAndClampsAtTheEnds) {
  const std::vector<log::OdometrySample> odom = {{1.0, {0, 0, 3.0}}, {2.0, {1, 2, -3.0}}};
  const Pose2 mid = OdometryAt(odom, 1.5);
  EXPECT_DOUBLE_EQ(mid.x, 0.5);
  EXPECT_DOUBLE_EQ(mid.y, 1.0);
  EXPECT_NEAR(std::abs(mid.yaw), std::numbers::pi, 1e-12);  // across the wrap, not through 0
  EXPECT_DOUBLE_EQ(OdometryAt(odom, 0.0).x, 0.0);
  EXPECT_DOUBLE_EQ(OdometryAt(odom, 5.0).x, 1.0);
  EXPECT_DOUBLE_EQ(OdometryAt({}, 1.0).x, 0.0);
}

TEST(Odometry, InformationGrowsInverselyWithTheMotionAboveTheFloors) {
  const OdometryNoise noise;
  // 2 m and 0.5 rad: sigma_t = 0.05 * 2 = 0.1 m, sigma_r = 0.05 * 0.5 + 0.01 * 2 = 0.045 rad.
  const Eigen::Matrix3d info = OdometryInformation({2.0, 0.0, 0.5}, noise);
  EXPECT_NEAR(info(0, 0), 1.0 / (0.1 * 0.1), 1e-9);
  EXPECT_NEAR(info(1, 1), 1.0 / (0.1 * 0.1), 1e-9);
  EXPECT_NEAR(info(2, 2), 1.0 / (0.045 * 0.045), 1e-9);
  EXPECT_EQ(info(0, 1), 0.0);
  // Standing still: the floors (5 mm, 2 mrad).
  const Eigen::Matrix3d still = OdometryInformation({}, noise);
  EXPECT_NEAR(still(0, 0), 1.0 / (0.005 * 0.005), 1e-6);
  EXPECT_NEAR(still(2, 2), 1.0 / (0.002 * 0.002), 1e-6);
}

TEST(Odometry, ScaleIsTheLeastSquaresRatioWithItsPriorAndClamp) {
  OdometryScale none;
  EXPECT_EQ(none.Scale(), 1.0);  // the prior alone
  OdometryScale s(0.0);
  // Scans measure 2 % less than the odometry, in any direction.
  s.Add({0.98, 0.0, 0.1}, {1.0, 0.0, 0.0});
  s.Add({0.0, -1.96, 0.0}, {0.0, -2.0, 0.0});
  EXPECT_NEAR(s.Scale(), 0.98, 1e-12);
  EXPECT_NEAR(s.EvidenceM(), 3.0, 1e-12);
  OdometryScale wild(0.0);
  wild.Add({3.0, 0.0, 0.0}, {1.0, 0.0, 0.0});
  EXPECT_EQ(wild.Scale(), OdometryScale::kMax);
  const Pose2 scaled = ScaledTranslation({1.0, -2.0, 0.3}, 0.5);
  EXPECT_EQ(scaled.x, 0.5);
  EXPECT_EQ(scaled.y, -1.0);
  EXPECT_EQ(scaled.yaw, 0.3);
}

}  // namespace
}  // namespace strata::geometry
