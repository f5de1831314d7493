// Issue 9: the back end against false loop closures. 10, 50 and 100 seeded random loop closures
// (random node pairs, random relative poses, the information of a real loop closure of the same
// graph, so their weight does not give them away) are added to intel.g2o and manhattan.g2o. With
// --robust dcs the solution's SE-Sync F over the true edges must stay within 1 % of the clean
// solution's F.
#include <gtest/gtest.h>

#include <cstdio>

#include "core/posegraph_solver/costs.h"
#include "core/posegraph_solver/solver.h"
#include "tests/support/false_loops.h"
#include "tests/support/testing.h"

namespace strata::posegraph_solver {
namespace {

struct Case {
  const char* file;
  int false_loops;
};

class FalseLoops : public ::testing::TestWithParam<Case> {};

TEST_P(FalseLoops, DcsStaysWithinOnePercentOfTheCleanSolution) {
  const Case& c = GetParam();
  STRATA_DATA_OR_SKIP(path, std::string("posegraphs/sesync/") + c.file);
  const posegraph::Graph clean = posegraph::ReadAnyGraph(path);
  Progress progress = Progress::Silent();
  SolveOptions sesync;
  sesync.objective = Objective::kSeSync;
  posegraph::Graph reference = clean;
  const double clean_f = Solve(reference, sesync, progress).sesync;

  posegraph::Graph noisy = testing::WithFalseLoops(clean, c.false_loops, 1000 + c.false_loops);
  std::vector<bool> true_edges(noisy.edges.size(), false);
  std::fill(true_edges.begin(), true_edges.begin() + clean.edges.size(), true);
  // Without the robust loss the false loops wreck the solution.
  posegraph::Graph plain = noisy;
  Solve(plain, sesync, progress);
  const double plain_f = SeSyncObjective(plain, true_edges);

  SolveOptions robust = sesync;
  robust.robust = Robust::kDcs;
  posegraph::Graph solved = noisy;
  const SolveReport r = Solve(solved, robust, progress);
  const double robust_f = SeSyncObjective(solved, true_edges);
  std::printf(
      "%s + %d false loops: F(true edges) clean %.6g, non-robust %.6g, dcs %.6g (%+.3f%%), %d set "
      "aside\n",
      c.file, c.false_loops, clean_f, plain_f, robust_f, 100 * (robust_f / clean_f - 1),
      r.outliers);
  EXPECT_GT(plain_f, 1.1 * clean_f);
  EXPECT_LE(robust_f, 1.01 * clean_f);
}

INSTANTIATE_TEST_SUITE_P(IntelAndManhattan, FalseLoops,
                         ::testing::Values(Case{"intel.g2o", 10}, Case{"intel.g2o", 50},
                                           Case{"intel.g2o", 100}, Case{"manhattan.g2o", 10},
                                           Case{"manhattan.g2o", 50}, Case{"manhattan.g2o", 100}),
                         [](const auto& info) {
                           std::string name = info.param.file;
                           return name.substr(0, name.find('.')) + "_" +
                                  std::to_string(info.param.false_loops);
                         });

}  // namespace
}  // namespace strata::posegraph_solver
