// The eight SE-Sync benchmark graphs with a published optimum (issues 4 and 23):
//  (a) --objective sesync: certified globally optimal (SE-Sync's certificate, λ_min ≥ −η), the
//      relative suboptimality bound at most 1e-6, and F within 1e-4 relative of SE-Sync's f* or
//      within the precision f* is printed with (4 significant digits: half a unit of the 4th is
//      up to 2.1e-4 relative, torus3D's 2.423e4; manhattan's certified 6431.39 is 9.5e-5 below
//      the printed 6.432e3);
//  (b) default χ²: within 0.1 % of the χ² reached by refining solution (a) with the χ² objective.
// And a local minimum caught on torus3D (the twisted start): uncertified with the escape off,
// certified at f* with it on.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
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
  const double half_digit = 0.5 * std::pow(10.0, std::floor(std::log10(b.sesync_optimum)) - 3);
  EXPECT_NEAR(ra.sesync, b.sesync_optimum, std::max(1e-4 * b.sesync_optimum, half_digit));
  const Certificate& c = ra.sesync_report.certificate;
  EXPECT_TRUE(c.certified) << b.file << " lambda_min " << c.lambda_min;
  EXPECT_LE(c.relative_suboptimality_bound, 1e-6) << b.file;
  EXPECT_NEAR(c.objective, ra.sesync, 1e-9 * ra.sesync);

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
      "%-20s F %.6g (f* %.4g, %+.3f%%, %d it, %.2f s, lambda_min %.3g, bound %.3g) | chi2 %.6g vs "
      "refined %.6g (%+.4f%%, %d it, %.2f s)\n",
      b.file, ra.sesync, b.sesync_optimum, 100 * (ra.sesync / b.sesync_optimum - 1), ra.iterations,
      seconds_a, c.lambda_min, c.relative_suboptimality_bound, rd.chi2, rr.chi2,
      100 * (rd.chi2 / rr.chi2 - 1), rd.iterations, seconds_b);
}

TEST(SeSyncLocalMinimum, TwistedTorusIsCaughtAndEscaped) {
  STRATA_DATA_OR_SKIP(path, "posegraphs/sesync/torus3D.g2o");
  const posegraph::Graph input = posegraph::ReadAnyGraph(path);
  Progress progress = Progress::Silent();
  SolveOptions options;
  options.objective = Objective::kSeSync;
  options.initialization = Initialization::kTwisted;
  options.escape = Escape::kNone;
  posegraph::Graph stuck = input;
  const SolveReport rs = Solve(stuck, options, progress);
  EXPECT_FALSE(rs.sesync_report.certificate.certified);
  EXPECT_LT(rs.sesync_report.certificate.lambda_min, -0.1);
  EXPECT_GT(rs.sesync, 1.5 * 24230);
  for (const Escape escape : {Escape::kChordal, Escape::kStaircase}) {
    options.escape = escape;
    posegraph::Graph g = input;
    const SolveReport r = Solve(g, options, progress);
    EXPECT_TRUE(r.sesync_report.certificate.certified) << Name(escape);
    EXPECT_NEAR(r.sesync, 24230, 5) << Name(escape);  // f* = 2.423e4
    std::printf("torus3D twisted: escape none F %.6g lambda_min %.3g; %s F %.6g (%s, rank %d)\n",
                rs.sesync, rs.sesync_report.certificate.lambda_min, Name(escape), r.sesync,
                r.sesync_report.escape.c_str(), r.sesync_report.staircase_rank);
  }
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
