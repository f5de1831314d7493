// Issue 9, the back end against false loop closures on the simulated log's graph: 10, 50 and 100
// seeded random false loop closures (random node pairs at least 10 keyframes apart, random
// relative poses within 10 m and any yaw, the information of a real edge of the same graph so
// their weight does not give them away) are added to the graph strata-loopclose made from a
// simulated ward log. strata-optimize --robust dcs on it must give a trajectory whose ATE against
// the simulator's ground truth is within 1 % of the clean graph's (the same optimiser on the
// graph without false loops); without the robust option the false loops must do visible harm,
// so the test can fail. The intel and manhattan cases are stages/optimize/false_loops_test.cc.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "formats/log/log.h"
#include "formats/posegraph/posegraph.h"
#include "formats/trajectory/tum.h"
#include "stages/eval/eval.h"
#include "tests/support/false_loops.h"
#include "tests/support/testing.h"

namespace strata::reliability {
namespace {
namespace fs = std::filesystem;

std::string Q(const fs::path& p) { return "'" + p.string() + "'"; }

void Run(const std::string& command) {
  const testing::CommandResult r = testing::RunCommand(command + " 2>&1");
  ASSERT_EQ(r.exit_code, 0) << command << "\n" << r.output;
}

// sim (ward, no RGB-D) -> match -> loopclose, made once per process.
const fs::path& Work() {
  static const fs::path dir = [] {
    const fs::path d = testing::ProcessScratchDir("false-loops-sim");
    Run(Q(testing::ToolPath("sim")) + " " + Q(testing::SourceDir() / "examples/ward.json") +
        " --seed 3 --no-rgbd --max-duration 300 --out " + Q(d / "log"));
    Run(Q(testing::ToolPath("match")) + " " + Q(d / "log") + " --sensor laser --out " +
        Q(d / "match"));
    Run(Q(testing::ToolPath("loopclose")) + " " + Q(d / "match") + " " + Q(d / "log") +
        " --sensor laser --out " + Q(d / "loopclose"));
    return d;
  }();
  return dir;
}

// ATE (RMSE, m) of strata-optimize on `graph` with `robust` against the log's ground truth.
double OptimizedAte(const fs::path& graph, const std::string& robust, const fs::path& out) {
  Run(Q(testing::ToolPath("optimize")) + " " + Q(graph) + " --robust " + robust + " --out " +
      Q(out));
  const log::LogReader log(Work() / "log");
  const eval::AteResult ate = eval::ComputeAte(trajectory::ReadTum(out / "trajectory.tum"),
                                               log.ReadGroundTruth(), eval::AteOptions{});
  EXPECT_GT(ate.translation_m.count, 100u);
  return ate.translation_m.rmse;
}

class FalseLoopsSim : public ::testing::TestWithParam<int> {};

TEST_P(FalseLoopsSim, DcsKeepsTheAteWithinOnePercentOfTheCleanGraph) {
  const int false_loops = GetParam();
  const fs::path scratch = testing::ScratchDir();
  const posegraph::Graph clean = posegraph::ReadGraphFolder(Work() / "loopclose");
  ASSERT_TRUE(clean.is_se2());
  ASSERT_GT(clean.nodes.size(), 50u);
  static const double clean_ate = OptimizedAte(Work() / "loopclose", "none", Work() / "clean");
  const fs::path noisy = scratch / "noisy.pgr";
  posegraph::WriteGraphFile(noisy, testing::WithFalseLoops(clean, false_loops, 2000 + false_loops));
  const double plain_ate = OptimizedAte(noisy, "none", scratch / "plain");
  const double dcs_ate = OptimizedAte(noisy, "dcs", scratch / "dcs");
  int loops = 0;
  for (const auto& e : clean.edges) loops += e.kind == posegraph::EdgeKind::kLoop;
  std::printf(
      "simulated ward (%zu nodes, %d true loops) + %d false loops: ATE clean %.4f m, non-robust "
      "%.4f m, dcs %.4f m (%+.2f %%)\n",
      clean.nodes.size(), loops, false_loops, clean_ate, plain_ate, dcs_ate,
      100 * (dcs_ate / clean_ate - 1));
  EXPECT_GT(plain_ate, 1.5 * clean_ate) << "the false loops do no harm: the test cannot fail";
  EXPECT_NEAR(dcs_ate, clean_ate, 0.01 * clean_ate);
}

INSTANTIATE_TEST_SUITE_P(Ward, FalseLoopsSim, ::testing::Values(10, 50, 100));

}  // namespace
}  // namespace strata::reliability
