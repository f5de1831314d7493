#include "stages/optimize/optimize.h"

#include <gtest/gtest.h>

#include <random>

#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "core/posegraph_solver/costs.h"
#include "formats/trajectory/tum.h"
#include "tests/support/testing.h"

namespace strata::optimize {
namespace {
namespace fs = std::filesystem;

std::string RunTool(const std::string& args) {
  const auto r = testing::RunCommand(testing::ToolPath("optimize").string() + " " + args);
  return std::to_string(r.exit_code) + "\n" + r.output;
}

TEST(OptimizeTool, IntelChi2ReachesTheOptimumAndWritesEveryFile) {
  STRATA_DATA_OR_SKIP(intel, "posegraphs/sesync/intel.g2o");
  const fs::path out = testing::ScratchDir() / "out";
  const auto r = testing::RunCommand(testing::ToolPath("optimize").string() + " " + intel.string() +
                                     " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const posegraph::Graph g2o = posegraph::ReadG2oFile(out / "graph.g2o");
  const posegraph::Graph input = posegraph::ReadG2oFile(intel);
  ASSERT_EQ(g2o.nodes.size(), input.nodes.size());
  for (size_t i = 0; i < g2o.nodes.size(); ++i) ASSERT_EQ(g2o.nodes[i].id, input.nodes[i].id);
  // The χ² optimum of intel.g2o is 45.00 (F there is about 54.5, not F* = 52.35).
  const double chi2 = posegraph_solver::Chi2(g2o);
  EXPECT_NEAR(chi2, 45.00, 0.045);
  EXPECT_GT(posegraph_solver::SeSyncObjective(g2o), 54.0);
  // Our folder reads back to the same graph, and solve.json agrees.
  const posegraph::Graph ours = posegraph::ReadAnyGraph(out);
  EXPECT_EQ(posegraph::EncodeGraph(ours),
            posegraph::EncodeGraph(posegraph::ReadG2oFile(out / "graph.g2o")));
  const Json report = ReadJsonFile(out / "solve.json");
  EXPECT_EQ(report["format"], "strata.optimize_report");
  EXPECT_NEAR(report["chi2"].get<double>(), chi2, 1e-9 * chi2);
  EXPECT_GT(report["input_chi2"].get<double>(), 10 * chi2);  // the file's own poses are far off
  const Json manifest = ReadJsonFile(out / "manifest.json");
  EXPECT_EQ(manifest["format"], "strata.posegraph");
  EXPECT_EQ(manifest["options"]["objective"], "chi2");
  EXPECT_FALSE(fs::exists(out / "trajectory.tum"));  // g2o has no stamps

  // Deterministic, for any thread count.
  const fs::path again = out.parent_path() / "again";
  const auto r2 = testing::RunCommand(testing::ToolPath("optimize").string() + " " +
                                      intel.string() + " --threads 2 --out " + again.string());
  ASSERT_EQ(r2.exit_code, 0) << r2.output;
  for (const char* f :
       {"graph.g2o", "graph.pgr", "solve.json", "certificate.json", "manifest.json"}) {
    EXPECT_EQ(ReadFileText(out / f), ReadFileText(again / f)) << f;
  }

  // The certificate: of the SE-Sync F optimum (52.35, SE-Sync's f*) the χ² solve started from.
  const Json c = ReadJsonFile(out / "certificate.json");
  EXPECT_EQ(c["format"], "strata.certificate");
  EXPECT_EQ(c["version"], 2);
  EXPECT_EQ(c["relaxation_exact"], true);
  EXPECT_TRUE(c["certified"].get<bool>());
  EXPECT_GE(c["lambda_min"].get<double>(), -c["eta"].get<double>());
  EXPECT_NEAR(c["objective_F"].get<double>(), 52.35, 0.005);
  EXPECT_LE(c["relative_suboptimality_bound"].get<double>(), 1e-6);
  EXPECT_EQ(c["escape"], "none");
  EXPECT_EQ(manifest["certified"], true);
  EXPECT_NE(r.output.find("certified globally optimal"), std::string::npos) << r.output;
  EXPECT_TRUE(ReadJsonFile(out / "resources.json").contains("certificate_s"));
}

// A local minimum caught: MIT.g2o from its odometry chain ends at a stationary point of F
// (355.9) far above the optimum (61.15); with the escape off the certificate fails (λ_min
// clearly negative), the tool still exits 0 and warns on stderr and in the manifest. With each
// escape the same start ends certified at the optimum.
TEST(OptimizeTool, LocalMinimumFromOdometryIsCaughtAndEscaped) {
  STRATA_DATA_OR_SKIP(mit, "posegraphs/sesync/MIT.g2o");
  const fs::path dir = testing::ScratchDir();
  const std::string common = mit.string() + " --objective sesync --init tree";
  const auto stuck = testing::RunCommand(testing::ToolPath("optimize").string() + " " + common +
                                         " --escape none --out " + (dir / "none").string());
  ASSERT_EQ(stuck.exit_code, 0) << stuck.output;
  EXPECT_NE(stuck.output.find("warning: not certified"), std::string::npos) << stuck.output;
  const Json c = ReadJsonFile(dir / "none/certificate.json");
  EXPECT_FALSE(c["certified"].get<bool>());
  EXPECT_LT(c["lambda_min"].get<double>(), -0.1);
  EXPECT_GT(c["objective_F"].get<double>(), 1.5 * 61.15);
  const Json manifest = ReadJsonFile(dir / "none/manifest.json");
  EXPECT_EQ(manifest["certified"], false);
  ASSERT_TRUE(manifest.contains("warnings"));
  EXPECT_NE(manifest["warnings"][0].get<std::string>().find("not certified"), std::string::npos);
  for (const char* escape : {"chordal", "staircase"}) {
    const fs::path out = dir / escape;
    const auto r = testing::RunCommand(testing::ToolPath("optimize").string() + " " + common +
                                       " --escape " + escape + " --out " + out.string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const Json e = ReadJsonFile(out / "certificate.json");
    EXPECT_TRUE(e["certified"].get<bool>()) << escape;
    EXPECT_EQ(e["escape"], std::string(escape) == "chordal" ? "chordal restart" : "staircase");
    EXPECT_NEAR(e["objective_F"].get<double>(), 61.1541, 61.1541 * 1e-6) << escape;
    EXPECT_NEAR(posegraph_solver::SeSyncObjective(posegraph::ReadG2oFile(out / "graph.g2o")),
                61.1541, 61.1541 * 1e-6);
    if (std::string(escape) == "staircase") {
      EXPECT_GT(e["staircase_rank"].get<int>(), 2);
    }
  }
}

TEST(OptimizeTool, CsailWithoutVerticesReachesTheSeSyncOptimum) {
  STRATA_DATA_OR_SKIP(csail, "posegraphs/sesync/CSAIL.g2o");
  const fs::path out = testing::ScratchDir();
  const auto r = testing::RunCommand(testing::ToolPath("optimize").string() + " " + csail.string() +
                                     " --objective sesync --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const posegraph::Graph g = posegraph::ReadG2oFile(out / "graph.g2o");
  EXPECT_EQ(g.nodes.size(), 1045u);
  EXPECT_NEAR(posegraph_solver::SeSyncObjective(g), 31.70, 31.70 * 1e-3);  // SE-Sync certified f*
}

// A start far from the truth (every pose scrambled) must not matter: the chordal
// initialisation ignores the input poses.
TEST(Optimize, PoorStartReachesTheSameOptimum) {
  STRATA_DATA_OR_SKIP(intel, "posegraphs/sesync/intel.g2o");
  posegraph::Graph g = posegraph::ReadG2oFile(intel);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-50.0, 50.0), a(-3.14, 3.14);
  for (size_t i = 1; i < g.nodes.size(); ++i) g.nodes[i].pose2 = {u(rng), u(rng), a(rng)};
  const fs::path dir = testing::ScratchDir();
  posegraph::WriteGraphFolder(dir / "scrambled", g, Manifest{});
  Options o;
  o.graph = dir / "scrambled";
  o.out = dir / "out";
  Progress p = Progress::Silent();
  const Result r = optimize::Run(o, p);
  EXPECT_GT(r.input_chi2, 1e6);
  EXPECT_NEAR(r.report.chi2, 45.00, 0.045);
  // From the scrambled poses without a global initialisation, Levenberg-Marquardt alone is
  // stuck; the certified F solve it starts from by default is not.
  o.init = "none";
  o.certify = false;
  o.out = dir / "out-none";
  const Result stuck = optimize::Run(o, p);
  EXPECT_GT(stuck.report.chi2, 2 * r.report.chi2);
  o.certify = true;
  o.out = dir / "out-none-certified";
  const Result certified = optimize::Run(o, p);
  EXPECT_TRUE(certified.report.sesync_report.certificate.certified);
  EXPECT_NEAR(certified.report.chi2, 45.00, 0.045);
}

TEST(Optimize, StampedGraphWritesTrajectory) {
  std::istringstream in(
      "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1.2 0 0\nVERTEX_SE2 2 2 0.1 1.5\n"
      "EDGE_SE2 0 1 1 0 0 100 0 0 100 0 1000\nEDGE_SE2 1 2 1 0 1.5707963267948966 100 0 0 100 0 "
      "1000\n"
      "EDGE_SE2 0 2 2 0 1.5707963267948966 100 0 0 100 0 1000\n");
  posegraph::Graph g = posegraph::ReadG2o(in, "mem.g2o");
  for (size_t i = 0; i < g.nodes.size(); ++i) g.nodes[i].stamp = 100.5 + i;
  const fs::path dir = testing::ScratchDir();
  posegraph::WriteGraphFolder(dir / "in", g, Manifest{});
  Options o;
  o.graph = dir / "in";
  o.out = dir / "out";
  Progress p = Progress::Silent();
  optimize::Run(o, p);
  const trajectory::Trajectory t = trajectory::ReadTum(dir / "out" / "trajectory.tum");
  ASSERT_EQ(t.size(), 3u);
  EXPECT_EQ(t[2].stamp, 102.5);
  EXPECT_NEAR(t[2].pose.translation().x(), 2.0, 1e-6);
  EXPECT_NEAR(t[2].pose.translation().y(), 0.0, 1e-6);
  EXPECT_EQ(t[2].pose.translation().z(), 0.0);
  const Json manifest = ReadJsonFile(dir / "out" / "manifest.json");
  EXPECT_EQ(manifest["files"][1]["role"], "trajectory");
}

TEST(OptimizeTool, BadInputFailsWithPositionAndWritesNothing) {
  const fs::path dir = testing::ScratchDir();
  WriteFileAtomic(
      dir / "bad.g2o",
      std::string("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2 0 1 1 0 nan 1 0 0 1 0 1\n"));
  std::string out = RunTool((dir / "bad.g2o").string() + " --out " + (dir / "out").string());
  EXPECT_EQ(out.substr(0, 2), "1\n") << out;
  EXPECT_NE(out.find("bad.g2o:3: dtheta is not finite"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir / "out" / "manifest.json"));
  EXPECT_FALSE(fs::exists(dir / "out" / "graph.g2o"));
  // Disconnected graph.
  WriteFileAtomic(dir / "split.g2o",
                  std::string("EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\nEDGE_SE2 2 3 1 0 0 1 0 0 1 0 1\n"));
  out = RunTool((dir / "split.g2o").string() + " --out " + (dir / "out").string());
  EXPECT_EQ(out.substr(0, 2), "1\n") << out;
  EXPECT_NE(out.find("not connected"), std::string::npos) << out;
  out = RunTool((dir / "bad.g2o").string() + " --objective foo --out " + (dir / "out").string());
  EXPECT_EQ(out.substr(0, 2), "2\n") << out;
  out = RunTool((dir / "missing.g2o").string() + " --out " + (dir / "out").string());
  EXPECT_EQ(out.substr(0, 2), "1\n") << out;
  EXPECT_FALSE(fs::exists(dir / "out" / "manifest.json"));
}

}  // namespace
}  // namespace strata::optimize
