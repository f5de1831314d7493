#include <gtest/gtest.h>

#include <memory>
#include <random>

#include <ceres/ceres.h>

#include "common/error.h"

#include "core/posegraph_solver/chordal.h"
#include "core/posegraph_solver/costs.h"
#include "core/posegraph_solver/residuals.h"
#include "core/posegraph_solver/solver.h"
#include "tests/support/testing.h"

namespace strata::posegraph_solver {
namespace {

using posegraph::Dimension;
using posegraph::Edge;
using posegraph::EdgeKind;
using posegraph::Graph;
using posegraph::Node;

Eigen::Isometry3d RandomPose(std::mt19937& rng, double scale) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
  p.translation() = scale * Eigen::Vector3d(n(rng), n(rng), n(rng));
  return p;
}

// A noise-free graph: a random walk of `n` poses, odometry edges plus loops, with a
// non-diagonal information.
Graph ExactGraph(Dimension d, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Graph graph;
  graph.dimension = d;
  for (int i = 0; i < n; ++i) {
    Node node;
    node.id = i;
    if (d == Dimension::kSE2) {
      node.pose2 = i == 0
                       ? Pose2{}
                       : graph.nodes.back().pose2 * Pose2{1.0 + 0.2 * g(rng), 0.3 * g(rng), g(rng)};
    } else {
      node.pose3 =
          i == 0 ? Eigen::Isometry3d::Identity() : graph.nodes.back().pose3 * RandomPose(rng, 1.0);
    }
    graph.nodes.push_back(node);
  }
  auto add = [&](int a, int b) {
    Edge e;
    e.from = a;
    e.to = b;
    e.kind = b == a + 1 ? EdgeKind::kOdometry : EdgeKind::kLoop;
    e.switchable = e.kind == EdgeKind::kLoop;
    if (d == Dimension::kSE2) {
      e.measurement2 = Between(graph.nodes[a].pose2, graph.nodes[b].pose2);
      e.information2 << 50, 10, 2, 10, 40, 3, 2, 3, 500;
    } else {
      e.measurement3 = graph.nodes[a].pose3.inverse() * graph.nodes[b].pose3;
      Eigen::Matrix<double, 6, 6> m;
      for (int r = 0; r < 6; ++r) {
        for (int c = 0; c < 6; ++c) m(r, c) = g(rng);
      }
      e.information3 = m * m.transpose() + 10 * Eigen::Matrix<double, 6, 6>::Identity();
    }
    graph.edges.push_back(e);
  };
  for (int i = 0; i + 1 < n; ++i) add(i, i + 1);
  for (int i = 0; i + 7 < n; i += 3) add(i, i + 7);
  return graph;
}

double MaxPoseError(const Graph& a, const Graph& b) {
  double worst = 0;
  for (size_t i = 0; i < a.nodes.size(); ++i) {
    if (a.is_se2()) {
      worst = std::max({worst, std::abs(a.nodes[i].pose2.x - b.nodes[i].pose2.x),
                        std::abs(a.nodes[i].pose2.y - b.nodes[i].pose2.y),
                        std::abs(NormalizeAngle(a.nodes[i].pose2.yaw - b.nodes[i].pose2.yaw))});
    } else {
      worst = std::max(
          worst, (a.nodes[i].pose3.matrix() - b.nodes[i].pose3.matrix()).cwiseAbs().maxCoeff());
    }
  }
  return worst;
}

TEST(Costs, HandComputedSe2Terms) {
  Graph g = ExactGraph(Dimension::kSE2, 2, 1);
  g.nodes[0].pose2 = {0, 0, 0};
  g.nodes[1].pose2 = {1, 0, 0.1};
  g.edges[0].measurement2 = {1, 0, 0};
  g.edges[0].information2 << 4, 0, 0, 0, 4, 0, 0, 0, 100;
  // e = (0, 0, 0.1): χ² = 100·0.01; F = κ·4(1 − cos 0.1) with κ = 100, τ irrelevant (t exact).
  EXPECT_NEAR(Chi2(g), 1.0, 1e-12);
  EXPECT_NEAR(SeSyncObjective(g), 400 * (1 - std::cos(0.1)), 1e-12);
  // Translation error expressed in the measurement frame (g2o): rotate the measurement.
  g.edges[0].measurement2 = {1, 0, 0.1};
  g.nodes[1].pose2 = {1, 0.5, 0.1};
  const Eigen::VectorXd e = EdgeError(g, g.edges[0], g.nodes[0], g.nodes[1]);
  EXPECT_NEAR(e(0), 0.5 * std::sin(0.1), 1e-12);
  EXPECT_NEAR(e(1), 0.5 * std::cos(0.1), 1e-12);
  EXPECT_NEAR(e(2), 0.0, 1e-12);
  EXPECT_NEAR(SeSyncObjective(g), 2.0 / (0.25 + 0.25) * 0.25, 1e-12);  // τ = 2/tr(Ω_tt⁻¹) = 4
}

// ‖U e‖² = eᵀ Ω e needs the upper Cholesky factor; the lower one (Ceres' example) is wrong
// for a non-diagonal Ω.
TEST(Costs, SquareRootInformationIsTheUpperFactor) {
  Graph g = ExactGraph(Dimension::kSE3, 2, 2);
  const Eigen::MatrixXd u = SqrtInformation(g.edges[0], g.dimension);
  const Eigen::MatrixXd omega = g.edges[0].information3;
  Eigen::VectorXd e(6);
  e << 0.1, -0.2, 0.3, 0.05, -0.01, 0.02;
  EXPECT_NEAR((u * e).squaredNorm(), e.dot(omega * e), 1e-9);
  const Eigen::MatrixXd l = Eigen::LLT<Eigen::MatrixXd>(omega).matrixL();
  EXPECT_GT(std::abs((l * e).squaredNorm() - e.dot(omega * e)), 1e-3);
}

TEST(Costs, IndefiniteInformationDropsCrossTerms) {
  Graph g = ExactGraph(Dimension::kSE3, 2, 3);
  Eigen::Matrix<double, 6, 6> m = Eigen::Matrix<double, 6, 6>::Identity() * 10;
  m(2, 3) = m(3, 2) = 84022.3;  // as on cubicle.g2o line 5753
  g.edges[0].information3 = m;
  ASSERT_TRUE(posegraph::InformationIsUsable(m));
  const Eigen::MatrixXd eff = EffectiveInformation(g.edges[0], g.dimension);
  EXPECT_EQ(eff, Eigen::MatrixXd(Eigen::Matrix<double, 6, 6>::Identity() * 10));
}

TEST(Chordal, RecoversNoiseFreePosesFromNothing) {
  for (Dimension d : {Dimension::kSE2, Dimension::kSE3}) {
    const Graph truth = ExactGraph(d, 40, 4);
    Graph g = truth;
    for (size_t i = 1; i < g.nodes.size(); ++i) {
      g.nodes[i].pose2 = {};
      g.nodes[i].pose3 = Eigen::Isometry3d::Identity();
    }
    ChordalInitialize(g);
    EXPECT_LT(MaxPoseError(g, truth), 1e-9);
  }
}

TEST(Solver, BothObjectivesReachZeroOnExactGraphs) {
  for (Dimension d : {Dimension::kSE2, Dimension::kSE3}) {
    for (Objective o : {Objective::kChi2, Objective::kSeSync}) {
      const Graph truth = ExactGraph(d, 30, 5);
      Graph g = truth;
      std::mt19937 rng(9);
      for (size_t i = 1; i < g.nodes.size(); ++i) {  // a perturbed start
        g.nodes[i].pose2 = g.nodes[i].pose2 * Pose2{0.1, -0.1, 0.05};
        std::normal_distribution<double> n(0.0, 1.0);
        Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
        delta.linear() =
            Eigen::AngleAxisd(0.05, Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized())
                .toRotationMatrix();
        delta.translation() = 0.1 * Eigen::Vector3d(n(rng), n(rng), n(rng));
        g.nodes[i].pose3 = g.nodes[i].pose3 * delta;
      }
      SolveOptions options;
      options.objective = o;
      options.initialization = Initialization::kNone;
      Progress p = Progress::Silent();
      const SolveReport r = Solve(g, options, p);
      EXPECT_LT(r.final_objective, 1e-12) << Name(o);
      EXPECT_LT(MaxPoseError(g, truth), 1e-6) << Name(o);
    }
  }
}

// The analytic Jacobians of the SE(2) χ² cost against central differences, at random poses and
// measurements (the angle error kept away from the ±π wrap, where the residual jumps) and a full
// square-root information.
TEST(Se2Chi2Cost, AnalyticJacobiansMatchCentralDifferences) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-3.0, 3.0), small(-1.0, 1.0);
  Eigen::Matrix3d sqrt_info;
  sqrt_info << 2.0, 0.3, -0.1, 0.0, 1.5, 0.2, 0.0, 0.0, 4.0;
  for (int trial = 0; trial < 50; ++trial) {
    const Pose2 z{u(rng), u(rng), u(rng)};
    std::unique_ptr<ceres::CostFunction> cost(new Se2Chi2Analytic(z, sqrt_info));
    double p[2][3] = {{u(rng), u(rng), u(rng)}, {u(rng), u(rng), 0}};
    p[1][2] = p[0][2] + z.yaw + small(rng);
    double j[2][9], r[3];
    double* jacobians[] = {j[0], j[1]};
    const double* blocks[] = {p[0], p[1]};
    ASSERT_TRUE(cost->Evaluate(blocks, r, jacobians));
    const double h = 1e-6;
    for (int block = 0; block < 2; ++block) {
      for (int col = 0; col < 3; ++col) {
        double plus[3], minus[3];
        const double keep = p[block][col];
        p[block][col] = keep + h;
        cost->Evaluate(blocks, plus, nullptr);
        p[block][col] = keep - h;
        cost->Evaluate(blocks, minus, nullptr);
        p[block][col] = keep;
        for (int row = 0; row < 3; ++row) {
          EXPECT_NEAR(j[block][row * 3 + col], (plus[row] - minus[row]) / (2 * h), 1e-6)
              << "trial " << trial << " block " << block << " row " << row << " col " << col;
        }
      }
    }
  }
}

TEST(Solver, DisconnectedGraphIsAnError) {
  Graph g = ExactGraph(Dimension::kSE2, 5, 6);
  g.edges.erase(g.edges.begin() + 2);
  Progress p = Progress::Silent();
  EXPECT_THROW(Solve(g, SolveOptions{}, p), Error);
}

}  // namespace
}  // namespace strata::posegraph_solver
