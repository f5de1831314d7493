#include "stages/merge/visual_merge.h"

#include <gtest/gtest.h>

#include <random>

#include "common/error.h"
#include "common/manifest.h"
#include "tests/support/testing.h"

namespace strata::merge {
namespace {

using posegraph::Matrix6d;

// Exponential map of se(3) for ξ = (ρ, θ), as the right perturbation T · exp(ξ).
Eigen::Isometry3d Exp(const Eigen::Matrix<double, 6, 1>& xi) {
  const Eigen::Vector3d rho = xi.head<3>(), theta = xi.tail<3>();
  const double angle = theta.norm();
  Eigen::Matrix3d k;
  k << 0, -theta.z(), theta.y(), theta.z(), 0, -theta.x(), -theta.y(), theta.x(), 0;
  Eigen::Matrix3d v = Eigen::Matrix3d::Identity();
  if (angle > 1e-12) {
    v += (1 - std::cos(angle)) / (angle * angle) * k +
         (angle - std::sin(angle)) / (angle * angle * angle) * k * k;
  }
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(
                   angle, angle > 1e-12 ? Eigen::Vector3d(theta / angle) : Eigen::Vector3d::UnitZ())
                   .toRotationMatrix();
  t.translation() = v * rho;
  return t;
}

Eigen::Vector3d Log2(const Pose2& p) { return {p.x, p.y, p.yaw}; }

// A Kinect mounted as on the simulated wheelchair: optical axes (z forward = base x), pitched
// down by 0.2 rad, 0.3 m forward and 1.0 m up.
Eigen::Isometry3d Mount() {
  Eigen::Matrix3d optical;
  optical << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  Eigen::Isometry3d b = Eigen::Isometry3d::Identity();
  b.linear() = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()).toRotationMatrix() * optical;
  b.translation() = Eigen::Vector3d(0.3, 0.02, 1.0);
  return b;
}

// The planar covariance of a camera-frame fit, propagated analytically, matches the sample
// covariance of the planar base-frame errors of perturbed fits (Monte Carlo through the exact
// maps: exp, base_from_camera conjugation, planar projection).
TEST(VisualMerge, PlanarCovarianceMatchesMonteCarlo) {
  // An anisotropic camera-frame information (depth axis z weakest), g2o error order.
  Matrix6d cov_xi = Matrix6d::Zero();  // over (ρ, θ)
  Eigen::Matrix<double, 6, 1> sigma;
  sigma << 0.004, 0.006, 0.02, 0.003, 0.002, 0.004;
  cov_xi.diagonal() = sigma.cwiseProduct(sigma);
  cov_xi(0, 4) = cov_xi(4, 0) = 0.5 * sigma(0) * sigma(4);
  cov_xi(2, 3) = cov_xi(3, 2) = -0.4 * sigma(2) * sigma(3);
  Eigen::Matrix<double, 6, 1> d;
  d << 1, 1, 1, 0.5, 0.5, 0.5;  // e = (ρ, θ/2)
  const Matrix6d information = (d.asDiagonal() * cov_xi * d.asDiagonal()).inverse();
  const Eigen::Isometry3d b = Mount();
  Eigen::Isometry3d t_c = Eigen::Isometry3d::Identity();
  t_c.linear() = Eigen::AngleAxisd(0.1, Eigen::Vector3d(0.1, 1, 0).normalized()).toRotationMatrix();
  t_c.translation() = Eigen::Vector3d(0.05, 0.01, 0.2);
  const Eigen::Matrix3d analytic = PlanarCovariance(information, b);

  const Eigen::LLT<Matrix6d> llt(cov_xi);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal;
  const Pose2 mean = Planar(b * t_c * b.inverse());
  const int n = 40000;
  Eigen::Matrix3d sample = Eigen::Matrix3d::Zero();
  for (int k = 0; k < n; ++k) {
    Eigen::Matrix<double, 6, 1> z;
    for (int i = 0; i < 6; ++i) z(i) = normal(rng);
    const Eigen::Matrix<double, 6, 1> xi = llt.matrixL() * z;
    const Pose2 p = Planar(b * t_c * Exp(xi) * b.inverse());
    const Eigen::Vector3d e = Log2(Between(mean, p));
    sample += e * e.transpose() / n;
  }
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const double scale = std::sqrt(analytic(i, i) * analytic(j, j));
      EXPECT_NEAR(sample(i, j), analytic(i, j), 0.03 * scale) << i << "," << j;
    }
  }
  // The camera's depth axis is the base's x: its large sigma lands on base x, not y.
  EXPECT_GT(analytic(0, 0), 5 * analytic(1, 1));
}

TEST(VisualMerge, ComposedCovarianceMatchesMonteCarlo) {
  const Pose2 a{0.12, -0.02, 0.05}, v{0.4, 0.1, 0.3}, c{-0.08, 0.01, -0.04};
  Eigen::Matrix3d ca = Eigen::Vector3d(1e-4, 4e-5, 2e-5).asDiagonal();
  Eigen::Matrix3d cv = Eigen::Vector3d(4e-4, 1e-4, 5e-5).asDiagonal();
  cv(0, 2) = cv(2, 0) = 5e-5;
  Eigen::Matrix3d cc = Eigen::Vector3d(9e-5, 3e-5, 4e-5).asDiagonal();
  const Eigen::Matrix3d analytic = ComposeCovariance(a, ca, v, cv, c, cc);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal;
  auto draw = [&](const Eigen::Matrix3d& cov) {
    const Eigen::Matrix3d l = cov.llt().matrixL();
    const Eigen::Vector3d x = l * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    return Pose2{x(0), x(1), x(2)};  // small: exp ≈ the pose with these coordinates
  };
  const Pose2 mean = a * v * c;
  const int n = 40000;
  Eigen::Matrix3d sample = Eigen::Matrix3d::Zero();
  for (int k = 0; k < n; ++k) {
    const Pose2 z = a * draw(ca) * v * draw(cv) * c * draw(cc);
    const Eigen::Vector3d e = Log2(Between(mean, z));
    sample += e * e.transpose() / n;
  }
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const double scale = std::sqrt(analytic(i, i) * analytic(j, j));
      EXPECT_NEAR(sample(i, j), analytic(i, j), 0.04 * scale) << i << "," << j;
    }
  }
}

TEST(VisualMerge, IndefiniteInformationIsAnError) {
  Matrix6d bad = Matrix6d::Identity();
  bad(2, 2) = -1;
  EXPECT_THROW(PlanarCovariance(bad, Eigen::Isometry3d::Identity()), Error);
}

// Bad input: an error naming the file and what was expected, and no output folder.
TEST(VisualMerge, LaserGraphWithoutStampsOrInSE3IsRefused) {
  const std::filesystem::path dir = testing::ScratchDir();
  posegraph::Graph g;
  g.dimension = posegraph::Dimension::kSE3;
  g.nodes.resize(1);
  Manifest m;
  m.tool = "visual_merge_test";
  posegraph::WriteGraphFolder(dir / "se3", g, m);
  g.dimension = posegraph::Dimension::kSE2;
  posegraph::WriteGraphFolder(dir / "no_stamps", g, m);
  Options o;
  o.features = dir / "extract";
  o.log = dir / "log";
  o.out = dir / "out";
  o.laser_graph = dir / "se3";
  std::string message = testing::ErrorMessage([&] { merge::Run(o); });
  EXPECT_NE(message.find("se3/manifest.json"), std::string::npos) << message;
  EXPECT_NE(message.find("must be SE(2)"), std::string::npos) << message;
  o.laser_graph = dir / "no_stamps";
  message = testing::ErrorMessage([&] { merge::Run(o); });
  EXPECT_NE(message.find("node 0 has no stamp"), std::string::npos) << message;
  EXPECT_FALSE(std::filesystem::exists(o.out));
}

}  // namespace
}  // namespace strata::merge
