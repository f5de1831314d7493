#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include <Eigen/Eigenvalues>

#include "common/error.h"
#include "core/visual/icp.h"
#include "core/visual/rigid.h"
#include "tests/support/test_poses.h"

namespace strata::visual {
namespace {

using test::MakePose;

double Uniform(SplitMix64& rng) { return static_cast<double>(rng.Next() >> 11) * 0x1.0p-53; }

// A room corner seen by a camera (optical frame, z forward): floor, back wall, side wall and a
// box on the floor, 2 x 2 m each, sampled at random about every 2.5 cm (every axis of motion is
// constrained), with 1 mm noise.
std::vector<Eigen::Vector3f> Corner(uint64_t seed) {
  SplitMix64 rng(seed);
  std::vector<Eigen::Vector3f> points;
  auto noise = [&] { return static_cast<float>((Uniform(rng) - 0.5) * 0.002); };
  for (int i = 0; i < 20000; ++i) {
    const float u = static_cast<float>(Uniform(rng)), v = static_cast<float>(Uniform(rng));
    switch (i % 4) {
      case 0:  // floor, 1 m below the camera (y down)
        points.emplace_back(-1.0f + 2 * u, 1.0f + noise(), 1.0f + 2 * v);
        break;
      case 1:  // back wall at z = 3
        points.emplace_back(-1.0f + 2 * u, -1.0f + 2 * v, 3.0f + noise());
        break;
      case 2:  // side wall at x = -1
        points.emplace_back(-1.0f + noise(), -1.0f + 2 * v, 1.0f + 2 * u);
        break;
      default:  // top of a box, 0.4 m high, 0.6 m wide
        points.emplace_back(-0.3f + 0.6f * u, 0.6f + noise(), 2.0f + 0.6f * v);
        break;
    }
  }
  return points;
}

std::vector<Eigen::Vector3f> Transformed(const std::vector<Eigen::Vector3f>& points,
                                         const Eigen::Isometry3d& t) {
  std::vector<Eigen::Vector3f> out;
  for (const auto& p : points) out.push_back((t * p.cast<double>()).cast<float>());
  return out;
}

double RotationDeg(const Eigen::Isometry3d& t) {
  return Eigen::AngleAxisd(t.linear()).angle() * 180.0 / M_PI;
}

struct Scene {
  Eigen::Isometry3d a_from_b = MakePose(0.03, -0.05, 0.02, 0.04, -0.01, 0.06);
  std::vector<Eigen::Vector3f> a = Corner(1);
  std::vector<Eigen::Vector3f> b = Transformed(Corner(2), a_from_b.inverse());
  // RANSAC's answer, 1 cm and about 1 degree off.
  Eigen::Isometry3d guess = a_from_b * MakePose(0.01, 0.01, -0.01, 0.01, -0.005, 0.005);
  IcpOptions options;
  Scene() { options.voxel_m = 0.02; }
};

TEST(RefineIcp, RecoversTheMotionFromAnOffGuess) {
  const Scene s;
  const IcpResult r = RefineIcp(s.a, s.b, s.guess, s.options);
  ASSERT_TRUE(r.success);
  const Eigen::Isometry3d error = s.a_from_b.inverse() * r.a_from_b;
  EXPECT_LT(error.translation().norm(), 0.002) << error.translation().transpose();
  EXPECT_LT(RotationDeg(error), 0.1) << RotationDeg(error);
  EXPECT_GT(r.overlap, 0.8) << r.overlap;  // b's border strips (up to 6 cm) are outside a
  // Points lie on their planes within the noise; edges and corners add some: under a quarter voxel.
  EXPECT_LT(r.rmse_m, 0.25 * s.options.voxel_m);
  // Information: symmetric, positive definite (every axis constrained by the three planes).
  EXPECT_LT((r.information - r.information.transpose()).norm(), 1e-9 * r.information.norm());
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Matrix6d>(r.information).eigenvalues().minCoeff(), 0);
}

TEST(RefineIcp, GaussNewtonConvergesInFewIterations) {
  const Scene s;
  const IcpResult r = RefineIcp(s.a, s.b, s.guess, s.options);
  ASSERT_TRUE(r.success);
  // Re-associating every iteration, Gauss-Newton on the 6x6 normal equations converges from a
  // 1 cm / 1 degree guess in a handful of steps.
  EXPECT_GE(r.iterations, 2);
  EXPECT_LE(r.iterations, 8) << r.iterations;
}

TEST(RefineIcp, ProjectiveAssociationFindsEveryPointOfTheSameCloud) {
  Scene s;
  // A cloud onto itself: every point's nearest is itself (distance 0), wherever it projects, at
  // every depth band of the index (1 to 3.2 m here), so every point with a normal is a
  // correspondence of the information pass; the residuals and the motion are zero.
  const IcpResult r = RefineIcp(s.a, s.a, Eigen::Isometry3d::Identity(), s.options);
  ASSERT_TRUE(r.success);
  const IcpCloud a(s.a, s.options);
  EXPECT_EQ(static_cast<size_t>(r.correspondences), a.planar_size());
  // Without a normal: only points on the scene's borders (under half their neighbours), 6 %.
  EXPECT_GT(a.planar_size(), 0.9 * a.size());
  EXPECT_LT(r.rmse_m, 1e-6);
  EXPECT_LT(r.a_from_b.translation().norm(), 1e-6);
  EXPECT_LT(RotationDeg(r.a_from_b), 1e-4);
}

TEST(RefineIcp, PreparedCloudsGiveTheSameResultFromAnyThread) {
  const Scene s;
  const IcpResult once = RefineIcp(s.a, s.b, s.guess, s.options);
  const IcpCloud a(s.a, s.options), b(s.b, s.options);
  EXPECT_GT(a.size(), 1000u);
  // The same prepared clouds in several pairs at once, as visual match shares them.
  IcpResult results[3];
  std::thread t1([&] { results[1] = RefineIcp(a, b, s.guess, s.options); });
  std::thread t2([&] { results[2] = RefineIcp(a, b, s.guess, s.options); });
  results[0] = RefineIcp(a, b, s.guess, s.options);
  t1.join();
  t2.join();
  for (const IcpResult& r : results) {
    EXPECT_EQ(r.success, once.success);
    EXPECT_EQ(r.a_from_b.matrix(), once.a_from_b.matrix());
    EXPECT_EQ(r.information, once.information);
    EXPECT_EQ(r.correspondences, once.correspondences);
  }
}

TEST(RefineIcp, RefusesCloudsThatDoNotOverlap) {
  Scene s;
  // b seen 3 m farther to the side: nothing within the correspondence distance.
  const IcpResult far = RefineIcp(s.a, s.b, s.a_from_b * MakePose(0, 0, 0, 3.0, 0, 0), s.options);
  EXPECT_FALSE(far.success);
  // Too few points to fit.
  const std::vector<Eigen::Vector3f> few(s.a.begin(), s.a.begin() + 20);
  EXPECT_FALSE(RefineIcp(s.a, few, s.guess, s.options).success);
  // The index's cell follows the voxel: no voxel, no index.
  s.options.voxel_m = 0;
  EXPECT_THROW(IcpCloud(s.a, s.options), Error);
}

TEST(RefineIcp, EveryFourthSourcePointRecoversTheMotionAsWell) {
  Scene s;
  const IcpResult all = RefineIcp(s.a, s.b, s.guess, s.options);
  s.options.source_stride = 4;
  const IcpResult r = RefineIcp(s.a, s.b, s.guess, s.options);
  ASSERT_TRUE(r.success);
  const Eigen::Isometry3d error = s.a_from_b.inverse() * r.a_from_b;
  EXPECT_LT(error.translation().norm(), 0.002) << error.translation().transpose();
  EXPECT_LT(RotationDeg(error), 0.1) << RotationDeg(error);
  EXPECT_GT(r.overlap, 0.8) << r.overlap;  // a share of the source points taken
  // A quarter of the residuals: about a quarter of the information.
  const double ratio = r.information.trace() / all.information.trace();
  EXPECT_GT(ratio, 0.2) << ratio;
  EXPECT_LT(ratio, 0.3) << ratio;
  EXPECT_NEAR(r.correspondences, all.correspondences / 4.0, 0.02 * all.correspondences);
  s.options.source_stride = 0;
  EXPECT_THROW(RefineIcp(s.a, s.b, s.guess, s.options), Error);
}

}  // namespace
}  // namespace strata::visual
