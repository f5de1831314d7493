// Issue 23 acceptance 3 on the one laser log whose graph is hard to certify: the Intel corrected
// log through the laser pipeline's tools with make map's options (laser.mk passes none) is
// certified; with a single loop search its graph's SE-Sync relaxation is not exact (the wheel
// odometry disagrees with the scan matches beyond its information and few loops close the long
// cycle), which the certificate reports with the relaxation's bound instead of a verdict it
// cannot prove.
#include <gtest/gtest.h>

#include <string>

#include "common/manifest.h"
#include "tests/support/testing.h"

namespace strata::optimize {
namespace {
namespace fs = std::filesystem;

void Sh(const std::string& command) {
  const auto r = testing::RunCommand(command + " 2>&1");
  ASSERT_EQ(r.exit_code, 0) << command << "\n" << r.output;
}

std::string Tool(const char* name) { return testing::ToolPath(name).string(); }

TEST(PipelineCertificate, IntelLaserGraph) {
  STRATA_DATA_OR_SKIP(log, "carmen/corrected/intel-corrected.log.gz");
  const fs::path w = testing::ScratchDir();
  Sh(Tool("import") + " carmen " + log.string() + " --unordered-stamps drop --out " +
     (w / "log").string());
  Sh(Tool("match") + " " + (w / "log").string() + " --sensor laser --out " +
     (w / "match").string());
  const std::string loopclose = Tool("loopclose") + " " + (w / "match").string() + " " +
                                (w / "log").string() + " --sensor laser";
  Sh(loopclose + " --out " + (w / "loopclose").string());
  const auto r = testing::RunCommand(Tool("optimize") + " " + (w / "loopclose").string() +
                                     " --out " + (w / "optimize").string() + " 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("certified globally optimal"), std::string::npos) << r.output;
  const Json c = ReadJsonFile(w / "optimize/certificate.json");
  EXPECT_TRUE(c.at("certified").get<bool>()) << c.dump();
  EXPECT_EQ(c.at("relaxation_exact"), true);
  EXPECT_LE(c.at("relative_suboptimality_bound").get<double>(), 1e-6);

  // One loop search: no rank-2 certificate exists; the relaxation's optimum (rank 3) bounds the
  // solution's suboptimality (measured 6.5e-4).
  Sh(loopclose + " --passes 1 --independent-partners 0 --out " + (w / "loopclose1").string());
  const auto r1 = testing::RunCommand(Tool("optimize") + " " + (w / "loopclose1").string() +
                                      " --out " + (w / "optimize1").string() + " 2>&1");
  ASSERT_EQ(r1.exit_code, 0) << r1.output;
  EXPECT_NE(r1.output.find("relaxation is not exact"), std::string::npos) << r1.output;
  const Json c1 = ReadJsonFile(w / "optimize1/certificate.json");
  EXPECT_FALSE(c1.at("certified").get<bool>());
  EXPECT_EQ(c1.at("relaxation_exact"), false);
  EXPECT_TRUE(c1.at("relaxation_certified").get<bool>());
  EXPECT_FALSE(c1.at("limit_reached").get<bool>());
  EXPECT_GT(c1.at("relaxation_rank").get<int>(), 2);
  const double f = c1.at("objective_F"), low = c1.at("lower_bound");
  EXPECT_LT(c1.at("relaxation_objective_F").get<double>(), f);
  EXPECT_LE(low, c1.at("relaxation_objective_F").get<double>());
  EXPECT_NEAR(c1.at("relative_suboptimality_bound").get<double>(), (f - low) / low, 1e-9);
  EXPECT_LT(c1.at("relative_suboptimality_bound").get<double>(), 1e-2);
  const Json manifest = ReadJsonFile(w / "optimize1/manifest.json");
  EXPECT_EQ(manifest.at("certified"), false);
  std::printf("intel: %s\nintel, one loop search: %s\n",
              ReadJsonFile(w / "optimize/manifest.json")
                  .at("metrics")
                  .at("pose_graph_certificate")
                  .get<std::string>()
                  .c_str(),
              manifest.at("warnings")[0].get<std::string>().c_str());
}

}  // namespace
}  // namespace strata::optimize
