// TfTree: chains through several frames, static and moving links, interpolation at a stamp.
#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "stages/import/tf_tree.h"
#include "tests/support/testing.h"

namespace strata::import {
namespace {

rosmsg::TransformStampedMsg Link(const std::string& parent, const std::string& child, double stamp,
                                 double x, double yaw) {
  rosmsg::TransformStampedMsg t;
  t.header.frame_id = parent;
  t.header.sec = static_cast<int64_t>(std::floor(stamp));
  t.header.nsec = static_cast<uint32_t>(std::llround((stamp - std::floor(stamp)) * 1e9));
  t.child_frame_id = child;
  t.translation = Eigen::Vector3d(x, 0, 0);
  t.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  return t;
}

double YawOf(const Eigen::Isometry3d& p) { return std::atan2(p.linear()(1, 0), p.linear()(0, 0)); }

TEST(TfTree, ChainOfStaticAndMovingLinksInterpolatedAtTheStamp) {
  TfTree tf;
  // odom -> base_footprint moves (x 0 -> 1 m, yaw 0 -> 0.2 rad over 1 s); base_footprint ->
  // base_link -> laser_mount -> laser are static.
  tf.Add(Link("odom", "base_footprint", 10.0, 0.0, 0.0), false, "t");
  tf.Add(Link("odom", "base_footprint", 11.0, 1.0, 0.2), false, "t");
  tf.Add(Link("base_footprint", "base_link", 0.0, 0.1, 0.0), true, "t");
  tf.Add(Link("base_link", "laser_mount", 0.0, 0.2, M_PI / 2), true, "t");
  tf.Add(Link("laser_mount", "laser", 0.0, 0.05, 0.0), true, "t");
  tf.Finalize();
  EXPECT_TRUE(tf.IsStatic("base_link", "laser"));
  EXPECT_FALSE(tf.IsStatic("odom", "laser"));
  EXPECT_EQ(tf.Chain("base_link", "laser"),
            (std::vector<std::string>{"laser", "laser_mount", "base_link"}));
  // base_link_from_laser: 0.2 forward, then 0.05 along the mount's x (turned 90 deg) = +y.
  const auto mount = tf.Lookup("base_link", "laser", 0, 0);
  ASSERT_TRUE(mount);
  EXPECT_NEAR(mount->translation().x(), 0.2, 1e-12);
  EXPECT_NEAR(mount->translation().y(), 0.05, 1e-12);
  EXPECT_NEAR(YawOf(*mount), M_PI / 2, 1e-12);
  // Halfway: odom_from_base_footprint = (0.5 m, yaw 0.1), then base_link 0.1 m ahead of it.
  const auto half = tf.Lookup("odom", "base_link", 10.5, 0);
  ASSERT_TRUE(half);
  EXPECT_NEAR(half->translation().x(), 0.5 + 0.1 * std::cos(0.1), 1e-12);
  EXPECT_NEAR(half->translation().y(), 0.1 * std::sin(0.1), 1e-12);
  EXPECT_NEAR(YawOf(*half), 0.1, 1e-12);
  // The inverse direction walks the same chain down.
  const auto inverse = tf.Lookup("base_link", "odom", 10.5, 0);
  ASSERT_TRUE(inverse);
  EXPECT_NEAR((*inverse * *half).translation().norm(), 0.0, 1e-12);
  EXPECT_EQ(tf.DynamicStamps("odom", "laser"), (std::vector<double>{10.0, 11.0}));
  // Outside the moving link's samples: no answer beyond the tolerance.
  std::string why;
  EXPECT_FALSE(tf.Lookup("odom", "base_link", 12.0, 0.5, &why));
  EXPECT_NE(why.find("no sample around the stamp"), std::string::npos);
  EXPECT_TRUE(tf.Lookup("odom", "base_link", 11.2, 0.5));
  // Not connected.
  EXPECT_FALSE(tf.Lookup("map", "laser", 10.5, 0, &why));
  EXPECT_NE(why.find("not connected"), std::string::npos);
}

TEST(TfTree, SpilledSamplesLoadOnlyForTheChainsAskedAndAnswerAsInMemory) {
  // The same recording into a tree that holds its samples and one that spills them: out of
  // order, two moving links, one link made static by a later /tf_static message.
  TfTree held, spilled;
  spilled.SpillSamples();
  for (TfTree* tf : {&held, &spilled}) {
    for (int i = 0; i < 2000; ++i) {
      const double stamp = 100.0 + 0.01 * ((i * 7919) % 2000);  // a permutation of the stamps
      tf->Add(Link("odom", "base_link", stamp, 0.001 * (stamp - 100.0) * 1000, 0.1 * stamp), false,
              "t");
      tf->Add(Link("map", "odom", stamp, 0.5, 0.01 * stamp), false, "t");
      tf->Add(Link("base_link", "laser", stamp, 0.2, 0.0), false, "t");
    }
    tf->Add(Link("base_link", "laser", 0.0, 0.3, 0.0), true, "t");
    tf->Finalize();
  }
  spilled.Load({{"odom", "laser"}});
  EXPECT_TRUE(spilled.IsStatic("base_link", "laser"));
  EXPECT_EQ(spilled.DynamicStamps("odom", "laser"), held.DynamicStamps("odom", "laser"));
  for (double stamp : {100.0, 100.005, 107.333, 119.99}) {
    const auto a = held.Lookup("odom", "laser", stamp, 0);
    const auto b = spilled.Lookup("odom", "laser", stamp, 0);
    ASSERT_TRUE(a && b);
    EXPECT_EQ(a->matrix(), b->matrix());  // bit for bit: the same samples in the same order
  }
  // map -> odom was not asked for: no samples, no answer (and the reason says so).
  std::string why;
  EXPECT_FALSE(spilled.Lookup("map", "odom", 105.0, 0, &why));
  EXPECT_NE(why.find("no samples loaded"), std::string::npos);
  EXPECT_TRUE(held.Lookup("map", "odom", 105.0, 0));
}

TEST(TfTree, AFrameWithTwoParentsIsAnError) {
  TfTree tf;
  tf.Add(Link("odom", "base_link", 1.0, 0.0, 0.0), false, "bag.bag: offset 7: topic /tf");
  EXPECT_NE(testing::ErrorMessage([&] {
              tf.Add(Link("map", "base_link", 1.0, 0.0, 0.0), false,
                     "bag.bag: offset 9: topic /tf");
            }).find("bag.bag: offset 9: topic /tf: frame 'base_link' has two parents"),
            std::string::npos);
}

}  // namespace
}  // namespace strata::import
