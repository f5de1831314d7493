// The full pipeline (pipelines/full.mk: laser graph SLAM + RGB-D keyframes placed on its
// trajectory) on a short simulated ward log, run through make as `make map` runs it, scored
// against the simulator's truth (issue 5 acceptance 4): the fused cloud's share of points within
// 5 cm of a true surface, and the ground/obstacle labels' precision and recall; and the
// trajectory with the visual edges merged into the laser graph (stages/merge) against the laser
// graph alone.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "common/file_io.h"
#include "common/manifest.h"
#include "formats/cloud/cloud.h"
#include "stages/eval/eval.h"
#include "tests/fullpipe/cloud_truth.h"
#include "tests/support/testing.h"

namespace strata::fullpipe {
namespace {
namespace fs = std::filesystem;

constexpr double kToleranceM = 0.05;

std::string Quote(const fs::path& p) { return "'" + p.string() + "'"; }

// make -f pipelines/run.mk (the rules `make map` runs) on the simulated ward cut to `seconds`.
void MakeFull(const fs::path& out, double seconds, const std::string& targets,
              const std::string& extra = "") {
  const std::string make = "cd " + Quote(testing::SourceDir()) +
                           " && env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make --no-print-directory "
                           "-f pipelines/run.mk PIPELINE=full DATA= WORLD=examples/ward.json "
                           "SEED=1 BIN=" +
                           Quote(testing::ToolPath("sim").parent_path()) + " OUT=" + Quote(out) +
                           " SIM_OPTS='--max-duration " + std::to_string(seconds) + "' " + extra;
  for (const std::string& goal : {std::string("log"), targets}) {
    const auto r = testing::RunCommand(make + " " + goal + " 2>&1 | grep -v Processed");
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
}

double AteRmse(const fs::path& estimate, const fs::path& truth) {
  return eval::ComputeAte(trajectory::ReadTum(estimate), trajectory::ReadTum(truth), {})
      .translation_m.rmse;
}

TEST(FullPipeline, WardCloudAgainstTheTrueWorld) {
  const fs::path out = testing::ScratchDir() / "ward";
  const fs::path w = out / "work";
  MakeFull(out, 30, (w / "cloudfuse/manifest.json").string());
  if (HasFatalFailure()) return;
  const Json m = ReadJsonFile(w / "cloudfuse/manifest.json");
  EXPECT_EQ(m["unplaced"], 0);
  EXPECT_EQ(m["options"]["poses"], "trajectory");
  const sim::World world = sim::LoadWorld(w / "log/truth/world.json");
  const fs::path truth = w / "log/groundtruth.tum";
  const double ate = AteRmse(w / "rasterize/trajectory.tum", truth);
  const CloudTruth t = ScoreCloud(cloud::ReadPcd(w / "cloudfuse/cloud.pcd"), world, kToleranceM,
                                  WorldFromMap(w / "rasterize/trajectory.tum", truth));
  std::printf("ward 30 s, laser trajectory ATE %.4f m: %s\n", ate,
              Describe(t, kToleranceM).c_str());
  // Measured (seed 1, 30 s, visual edges merged): 0.986 within 5 cm; ground precision 0.998
  // recall 0.974, obstacle precision 0.992 recall 0.999 (trajectory ATE 0.017 m; laser graph
  // alone: 0.912 within 5 cm, ATE 0.020 m).
  EXPECT_GT(t.points, 100000u);
  EXPECT_EQ(t.labelled, t.points);
  EXPECT_GT(t.within_share, 0.95);
  EXPECT_GT(t.ground.precision(), 0.97);
  EXPECT_GT(t.ground.recall(), 0.94);
  EXPECT_GT(t.obstacle.precision(), 0.97);
  EXPECT_GT(t.obstacle.recall(), 0.99);

  // Control: the same keyframes fused along the true trajectory are within 5 cm almost
  // everywhere (measured 0.997 on the full ward log), so the figures above measure the
  // trajectory's error, not the fusion's or the scorer's.
  const auto r = testing::RunCommand(Quote(testing::ToolPath("cloudfuse")) + " " + Quote(truth) +
                                     " " + Quote(w / "extract") + " --octomap false --out " +
                                     Quote(out / "true_poses") + " 2>&1 | grep -v Processed");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const CloudTruth c = ScoreCloud(cloud::ReadPcd(out / "true_poses/cloud.pcd"), world, kToleranceM,
                                  Eigen::Isometry3d::Identity());
  std::printf("ward 30 s, true trajectory: %s\n", Describe(c, kToleranceM).c_str());
  EXPECT_GT(c.within_share, 0.98);
  EXPECT_GT(c.ground.precision(), 0.98);
  EXPECT_GT(c.ground.recall(), 0.95);

  // Visual and laser constraints in one graph (stages/merge, on by default in full.mk): the
  // trajectory against the laser graph alone, optimised and rasterised the same way.
  const Json merge = ReadJsonFile(w / "merge/manifest.json");
  EXPECT_GT(merge["visual_edges"].get<int>(), 100);
  for (const auto& [tool, args] :
       {std::pair<std::string, std::string>{
            "optimize", Quote(w / "loopclose") + " --out " + Quote(out / "laser_only_optimize")},
        {"rasterize", Quote(out / "laser_only_optimize") + " " + Quote(w / "log") + " --out " +
                          Quote(out / "laser_only")}}) {
    const auto run = testing::RunCommand(Quote(testing::ToolPath(tool)) + " " + args + " 2>&1");
    ASSERT_EQ(run.exit_code, 0) << run.output;
  }
  const double laser_only = AteRmse(out / "laser_only/trajectory.tum", truth);
  std::printf("ward 30 s, ATE RMSE: %.4f m with the visual edges (%d merged), %.4f m laser only\n",
              ate, merge["visual_edges"].get<int>(), laser_only);
  EXPECT_LT(ate, laser_only);
}

}  // namespace
}  // namespace strata::fullpipe
