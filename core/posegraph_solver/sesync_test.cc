// SE-Sync's problem, solver and certificate (sesync_problem.h, riemannian.h, certificate.h,
// sesync.h) against independent evaluations: F from costs.h, the dense eigenvalues of Q − Λ
// (a test oracle only; the library never forms Q), on real graphs.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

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

}  // namespace
}  // namespace strata::posegraph_solver
