// Issue 4, acceptance 1: the eight SE-Sync benchmark graphs.
//  (a) --objective sesync: F within 0.1 % of SE-Sync's certified optimum;
//  (b) default χ²: within 0.1 % of the χ² reached by refining solution (a) with the χ² objective.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>

#include "core/posegraph_solver/costs.h"
#include "core/posegraph_solver/solver.h"
#include "tests/support/testing.h"

namespace strata::posegraph_solver {
namespace {

struct Benchmark {
  const char* file;
  double sesync_optimum;  // reference/sesync_optimal_costs.csv, 4 significant digits
};

class SeSyncBenchmarks : public ::testing::TestWithParam<Benchmark> {};

TEST_P(SeSyncBenchmarks, GlobalOptimumForBothObjectives) {
  const Benchmark& b = GetParam();
  STRATA_DATA_OR_SKIP(path, std::string("posegraphs/sesync/") + b.file);
  const posegraph::Graph input = posegraph::ReadAnyGraph(path);
  Progress progress = Progress::Silent();

  posegraph::Graph a = input;
  SolveOptions options;
  options.objective = Objective::kSeSync;
  auto start = std::chrono::steady_clock::now();
  const SolveReport ra = Solve(a, options, progress);
  const double seconds_a =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_NEAR(ra.sesync, b.sesync_optimum, 1e-3 * b.sesync_optimum);

  posegraph::Graph refined = a;
  SolveOptions refine;
  refine.initialization = Initialization::kNone;
  const SolveReport rr = Solve(refined, refine, progress);

  posegraph::Graph direct = input;
  start = std::chrono::steady_clock::now();
  const SolveReport rd = Solve(direct, SolveOptions{}, progress);
  const double seconds_b =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LE(rd.chi2, rr.chi2 * (1 + 1e-3));
  std::printf(
      "%-20s F %.6g (f* %.4g, %+.3f%%, %d it, %.2f s) | chi2 %.6g vs refined %.6g (%+.4f%%, %d it, "
      "%.2f s)\n",
      b.file, ra.sesync, b.sesync_optimum, 100 * (ra.sesync / b.sesync_optimum - 1), ra.iterations,
      seconds_a, rd.chi2, rr.chi2, 100 * (rd.chi2 / rr.chi2 - 1), rd.iterations, seconds_b);
}

INSTANTIATE_TEST_SUITE_P(
    All, SeSyncBenchmarks,
    ::testing::Values(Benchmark{"intel.g2o", 52.35}, Benchmark{"CSAIL.g2o", 31.70},
                      Benchmark{"manhattan.g2o", 6432}, Benchmark{"city10000.g2o", 638.6},
                      Benchmark{"sphere2500.g2o", 1687}, Benchmark{"torus3D.g2o", 24230},
                      Benchmark{"parking-garage.g2o", 1.263}, Benchmark{"cubicle.g2o", 717.1}),
    [](const auto& info) {
      std::string name = info.param.file;
      name = name.substr(0, name.find('.'));
      for (char& c : name) {
        if (c == '-') c = '_';
      }
      return name;
    });

}  // namespace
}  // namespace strata::posegraph_solver
