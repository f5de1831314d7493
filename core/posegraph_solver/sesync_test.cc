// SE-Sync's problem, solver and certificate (sesync_problem.h, riemannian.h, certificate.h,
// sesync.h) against independent evaluations: F from costs.h, the dense eigenvalues of Q − Λ
// (a test oracle only; the library never forms Q), on real graphs.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <random>

#include "core/posegraph_solver/certificate.h"
#include "core/posegraph_solver/chordal.h"
#include "core/posegraph_solver/costs.h"
#include "core/posegraph_solver/sesync.h"
#include "core/posegraph_solver/sesync_problem.h"
#include "tests/support/testing.h"

namespace strata::posegraph_solver {
namespace {

// Q as a dense matrix, column by column through the implicit product.
Eigen::MatrixXd DenseQ(const SeSyncProblem& problem) {
  const Eigen::Index dn = problem.d() * static_cast<Eigen::Index>(problem.n());
  return problem.QProduct(Eigen::MatrixXd::Identity(dn, dn));
}

Eigen::MatrixXd DenseLambda(const Eigen::MatrixXd& blocks, int d) {
  Eigen::MatrixXd l = Eigen::MatrixXd::Zero(blocks.rows(), blocks.rows());
  for (Eigen::Index i = 0; i < blocks.rows() / d; ++i) {
    l.block(d * i, d * i, d, d) = blocks.middleRows(d * i, d);
  }
  return l;
}

// F(X) with the translations eliminated equals costs.h's F of the poses WritePoses makes.
TEST(SeSyncProblem, ObjectiveMatchesTheEdgeSumAtTheOptimalTranslations) {
  STRATA_DATA_OR_SKIP(path, "posegraphs/sesync/MIT.g2o");
  posegraph::Graph graph = posegraph::ReadAnyGraph(path);
  const auto ends = EdgeEndpoints(graph);
  RandomInitialize(graph, ends, {}, 7);
  const SeSyncProblem problem(graph, ends, {});
  const Eigen::MatrixXd x = problem.RotationsOf(graph);
  const double f = problem.Objective(x);
  EXPECT_NEAR(f, SeSyncObjective(graph), 1e-9 * f);
  // The translations are optimal: moving any one raises F.
  posegraph::Graph moved = graph;
  moved.nodes[400].pose2.x += 1e-3;
  EXPECT_GT(SeSyncObjective(moved), SeSyncObjective(graph));
}

// The first `count` nodes of `graph` and the edges among them.
posegraph::Graph FirstNodes(const posegraph::Graph& graph, size_t count) {
  posegraph::Graph sub = graph;
  sub.nodes.resize(count);
  sub.edges.clear();
  for (const posegraph::Edge& e : graph.edges) {
    if (e.from < static_cast<int64_t>(count) && e.to < static_cast<int64_t>(count)) {
      sub.edges.push_back(e);
    }
  }
  return sub;
}

// λ_min of the certificate against the dense eigenvalues of Q − Λ, at a stationary point and at
// a non-stationary one, in 2D (simplicial factorisations: MIT's first 250 nodes) and 3D
// (supernodal: smallGrid3D).
TEST(Certificate, LambdaMinMatchesDenseEigenvalues) {
  STRATA_DATA_OR_SKIP(mit, "posegraphs/sesync/MIT.g2o");
  STRATA_DATA_OR_SKIP(grid, "posegraphs/sesync/smallGrid3D.g2o");
  const posegraph::Graph graphs[] = {FirstNodes(posegraph::ReadAnyGraph(mit), 250),
                                     posegraph::ReadAnyGraph(grid)};
  for (const posegraph::Graph& input : graphs) {
    for (const bool solved : {true, false}) {
      posegraph::Graph graph = input;
      const auto ends = EdgeEndpoints(graph);
      if (solved) {
        ChordalInitialize(graph, ends, {});
        SeSyncOptions options;
        options.certify = false;
        SolveSeSync(graph, ends, {}, options);
      } else {
        RandomInitialize(graph, ends, {}, 3);
      }
      const SeSyncProblem problem(graph, ends, {});
      const Eigen::MatrixXd x = problem.RotationsOf(graph);
      const Eigen::MatrixXd q = DenseQ(problem);
      const Eigen::MatrixXd lambda =
          DenseLambda(LagrangeBlocks(x, q * x, problem.d()), problem.d());
      const Eigen::MatrixXd s = q - lambda;
      const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (s + s.transpose()));
      const double dense_min = eig.eigenvalues()(0);
      const Certificate c = Certify(problem, x, 1e-6);
      const std::string what =
          std::string(input.is_se2() ? "2D " : "3D ") + (solved ? "solved" : "random");
      EXPECT_NEAR(c.lambda_min, dense_min, 1e-8 * std::max(1.0, std::abs(dense_min))) << what;
      EXPECT_EQ(c.certified, dense_min >= -1e-6) << what;
      EXPECT_EQ(c.certified, solved) << what;  // chordal + trust region reach f* on these
      std::printf("%s: lambda_min %.6g (dense %.6g), F %.6g, certified %d\n", what.c_str(),
                  c.lambda_min, dense_min, c.objective, c.certified);
    }
  }
}

// MIT.g2o with the yaw of every odometry edge corrupted far beyond its information (σ 0.2 rad,
// seeded): a graph whose measurements disagree as the Intel corrected log's wheel odometry does
// with its scan matches. SE-Sync's relaxation is not exact there: the staircase certifies a
// rank-r optimum below every rank-2 point, so no rank-2 certificate exists and the reported
// bound is the relaxation's. Checked against independent evaluations: the dense eigenvalues of
// Q − Λ at the certified rank-r point (its dual bound is valid) and rank-2 solves from random
// starts (none goes below that bound).
TEST(Certificate, InexactRelaxationBoundsTheOptimum) {
  STRATA_DATA_OR_SKIP(path, "posegraphs/sesync/MIT.g2o");
  posegraph::Graph graph = posegraph::ReadAnyGraph(path);
  std::mt19937 rng(5);
  auto gaussian = [&] {  // Box-Muller on the standard generator: the same numbers everywhere
    const double u1 = (static_cast<double>(rng()) + 1.0) / 4294967297.0;
    const double u2 = static_cast<double>(rng()) / 4294967296.0;
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  };
  for (posegraph::Edge& e : graph.edges) {
    if (std::abs(e.to - e.from) == 1) e.measurement2.yaw += 0.2 * gaussian();
  }
  const auto ends = EdgeEndpoints(graph);
  posegraph::Graph solved = graph;
  ChordalInitialize(solved, ends, {});
  const SeSyncReport r = SolveSeSync(solved, ends, {}, SeSyncOptions{});
  const Certificate& c = r.certificate;
  ASSERT_TRUE(r.relaxation_certified);
  EXPECT_FALSE(c.certified);
  EXPECT_FALSE(r.limit_reached);
  EXPECT_GT(r.relaxation_rank, 2);
  EXPECT_LT(r.relaxation_objective, c.objective * (1.0 - 1e-3));
  EXPECT_NEAR(c.objective, SeSyncObjective(solved), 1e-9 * c.objective);
  EXPECT_LE(c.lower_bound, r.relaxation_objective);
  EXPECT_NEAR(c.relative_suboptimality_bound, (c.objective - c.lower_bound) / c.lower_bound, 1e-12);
  EXPECT_GT(c.relative_suboptimality_bound, 1e-3);
  EXPECT_LT(c.relative_suboptimality_bound, 0.1);

  // The relaxation's bound, independently: S = Q − Λ at the rank-r point is PSD (dense).
  const SeSyncProblem problem(graph, ends, {});
  const Eigen::MatrixXd& xr = r.relaxation_x;
  ASSERT_EQ(xr.cols(), r.relaxation_rank);
  const Eigen::MatrixXd q = DenseQ(problem);
  const Eigen::MatrixXd s = q - DenseLambda(LagrangeBlocks(xr, q * xr, 2), 2);
  const double dense_min =
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(0.5 * (s + s.transpose())).eigenvalues()(0);
  EXPECT_GE(dense_min, -1e-6);
  EXPECT_NEAR(problem.Objective(xr), r.relaxation_objective, 1e-9 * r.relaxation_objective);
  // ... and no rank-2 point found from random starts lies below it.
  for (unsigned seed = 1; seed <= 4; ++seed) {
    posegraph::Graph g = graph;
    RandomInitialize(g, ends, {}, seed);
    SeSyncOptions none;
    none.escape = Escape::kNone;
    const SeSyncReport rs = SolveSeSync(g, ends, {}, none);
    EXPECT_GE(rs.objective, c.lower_bound) << seed;
    EXPECT_GE(rs.objective, r.relaxation_objective) << seed;
  }
  std::printf(
      "MIT, odometry yaw noise 0.2 rad: F %.6g (lambda_min %.3g), relaxation rank %d F %.6g, "
      "dense lambda_min there %.3g, relative bound %.3g\n",
      c.objective, c.lambda_min, r.relaxation_rank, r.relaxation_objective, dense_min,
      c.relative_suboptimality_bound);
}

}  // namespace
}  // namespace strata::posegraph_solver
