// strata-import cut: the window, the re-based odometry (first pose as asked, every relative
// motion kept), the ground truth untouched, a seed that gives the same pose again, bad windows.
#include <cmath>

#include <gtest/gtest.h>

#include "formats/log/log.h"
#include "tests/support/testing.h"

namespace strata {
namespace {
namespace fs = std::filesystem;
using testing::RunCommand;
using testing::ShellQuoted;
using testing::ToolPath;

TEST(CutLog, KeepsTheWindowAndReBasesTheOdometry) {
  const fs::path dir = testing::ScratchDir();
  const auto sim = RunCommand(ShellQuoted(ToolPath("sim")) + " " +
                              ShellQuoted(testing::SourceDir() / "examples/ward.json") +
                              " --no-rgbd --max-duration 12 --out " + ShellQuoted(dir / "log"));
  ASSERT_EQ(sim.exit_code, 0) << sim.output;
  auto cut = [&](const std::string& args, const fs::path& out) {
    return RunCommand(ShellQuoted(ToolPath("import")) + " cut " + ShellQuoted(dir / "log") + " " +
                      args + " --out " + ShellQuoted(out));
  };
  ASSERT_EQ(cut("--from 4 --to 9 --rebase 10 -20 2.5", dir / "cut").exit_code, 0);
  const log::LogReader whole(dir / "log"), part(dir / "cut");
  const auto odo = whole.ReadOdometry(), odo_cut = part.ReadOdometry();
  const auto scans = whole.ReadScans(), scans_cut = part.ReadScans();
  size_t first = 0;
  while (odo[first].stamp < 4.0) ++first;
  size_t in_window = 0;
  for (const auto& s : scans) in_window += s.stamp >= 4.0 && s.stamp <= 9.0;
  ASSERT_EQ(scans_cut.size(), in_window);
  size_t s0 = 0;
  while (scans[s0].stamp < 4.0) ++s0;
  EXPECT_EQ(scans_cut.front().ranges, scans[s0].ranges);
  EXPECT_GE(scans_cut.front().stamp, 4.0);
  EXPECT_LE(scans_cut.back().stamp, 9.0);
  ASSERT_GT(odo_cut.size(), 100u);
  EXPECT_EQ(odo_cut.front().stamp, odo[first].stamp);
  EXPECT_NEAR(odo_cut.front().odom_from_base.x, 10.0, 1e-9);
  EXPECT_NEAR(odo_cut.front().odom_from_base.y, -20.0, 1e-9);
  EXPECT_NEAR(odo_cut.front().odom_from_base.yaw, 2.5, 1e-9);
  for (size_t k = 1; k < odo_cut.size(); ++k) {
    const Pose2 a = Between(odo[first + k - 1].odom_from_base, odo[first + k].odom_from_base);
    const Pose2 b = Between(odo_cut[k - 1].odom_from_base, odo_cut[k].odom_from_base);
    ASSERT_NEAR(a.x, b.x, 1e-8);
    ASSERT_NEAR(a.y, b.y, 1e-8);
    ASSERT_NEAR(NormalizeAngle(a.yaw - b.yaw), 0.0, 1e-9);
  }
  // The truth keeps its frame: its rows in the window, the same poses.
  const auto truth = whole.ReadGroundTruth(), truth_cut = part.ReadGroundTruth();
  ASSERT_FALSE(truth_cut.empty());
  size_t t0 = 0;
  while (truth[t0].stamp < truth_cut.front().stamp) ++t0;
  EXPECT_NEAR((truth[t0].pose.translation() - truth_cut.front().pose.translation()).norm(), 0.0,
              1e-8);
  // A seed draws a pose, the same every time.
  ASSERT_EQ(cut("--from 4 --rebase-seed 5", dir / "seed1").exit_code, 0);
  ASSERT_EQ(cut("--from 4 --rebase-seed 5", dir / "seed2").exit_code, 0);
  const Pose2 p1 = log::LogReader(dir / "seed1").ReadOdometry().front().odom_from_base;
  const Pose2 p2 = log::LogReader(dir / "seed2").ReadOdometry().front().odom_from_base;
  EXPECT_EQ(p1.x, p2.x);
  EXPECT_EQ(p1.yaw, p2.yaw);
  EXPECT_GT(std::hypot(p1.x, p1.y), 1.0);
  // Bad windows: a usage error, or an error naming the log; nothing written.
  EXPECT_EQ(cut("--from 9 --to 4", dir / "bad1").exit_code, 2);
  const auto empty = cut("--from 100 --to 200", dir / "bad2");
  EXPECT_EQ(empty.exit_code, 1);
  EXPECT_NE(empty.output.find("manifest.json: no scan or RGB-D frame between"), std::string::npos)
      << empty.output;
  EXPECT_FALSE(fs::exists(dir / "bad2/manifest.json"));
}

}  // namespace
}  // namespace strata
