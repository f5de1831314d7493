// Issue 17 acceptance 4 on the real robot's two sessions (rosbag/ros1/kidnap_may16_before.bag and
// _after.bag: one recording cut at a kidnap, the robot carried elsewhere between them), as a user
// runs it: make map DATA="before.bag after.bag", scored with strata-eval crispness.
//
// Acceptance 4 is NOT met, and this test pins what happens instead. The after session (9.7 m of
// trajectory) overlaps the before map along one corridor only, seen by a 5.6 m laser: both of
// its 8-m submaps are refused (one scores 0.542 < 0.55, the other is degenerate, Hessian
// eigenvalue ratio 0.075 < 0.15: its place along the corridor is not determined), so strata-align
// does not force it in; the bundle keeps it as its own map (issue item 3), its layers unmixed.
// (Forced with --submap-length 1.2 --degenerate-ratio 0 --min-support 2 it is aligned by 2
// submaps at (2.82, 2.75, -0.403), and the merged grid is then less crisp for the before scans,
// median 1.0 cell against 0.0 on its own map: measured, in the closing note.)
#include <cstdio>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "common/file_io.h"
#include "common/manifest.h"
#include "tests/support/testing.h"

namespace strata::align::test {
namespace {
namespace fs = std::filesystem;
using ::strata::testing::RunCommand;
using ::strata::testing::ShellQuoted;

Json Crispness(const fs::path& grid, const fs::path& trajectory, const fs::path& log) {
  const auto r =
      RunCommand(ShellQuoted(testing::ToolPath("eval")) + " crispness " + ShellQuoted(grid) + " " +
                 ShellQuoted(trajectory) + " " + ShellQuoted(log) + " 2>&1");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return ParseJson(r.output, "strata-eval crispness");
}

TEST(AlignKidnap, TheKidnappedSessionIsKeptAsItsOwnMap) {
  STRATA_DATA_OR_SKIP(before, "rosbag/ros1/kidnap_may16_before.bag");
  STRATA_DATA_OR_SKIP(after, "rosbag/ros1/kidnap_may16_after.bag");
  const fs::path out = testing::ScratchDir() / "bundle";
  const fs::path build = testing::ToolPath("import").parent_path().parent_path();
  const auto r = RunCommand(
      "cd " + ShellQuoted(testing::SourceDir()) +
      " && env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make --no-print-directory -j2 -o tools map "
      "BUILD=" +
      ShellQuoted(build) + " OUT=" + ShellQuoted(out) + " DATA=\"" + before.string() + " " +
      after.string() + "\" 2>&1 | tail -n 30");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ASSERT_TRUE(fs::exists(out / "manifest.json")) << r.output;

  // One bundle listing both sessions; the after one not aligned, with strata-align's reason.
  const Json manifest = ReadJsonFile(out / "manifest.json");
  ASSERT_EQ(manifest["sessions"].size(), 2u);
  EXPECT_TRUE(manifest["sessions"][0]["aligned"].get<bool>());
  const Json& b = manifest["sessions"][1];
  std::printf("kidnap: after session: %s (%s)\n", b["alignment"].get<std::string>().c_str(),
              b["reason"].get<std::string>().c_str());
  EXPECT_FALSE(b["aligned"].get<bool>());
  EXPECT_EQ(b["map"], "sessions/1");
  // No candidate accepted; every match found refused for its score or its degeneracy.
  const Json audit = ReadJsonFile(out / "joint/align/align.json");
  for (const Json& c : audit["candidates"]) {
    EXPECT_FALSE(c["accepted"].get<bool>());
    const std::string reason = c["reason"];
    std::printf("kidnap: submap %d (nodes %d..%d): %s\n", c["submap"].get<int>(),
                c["first"].get<int>(), c["last"].get<int>(), reason.c_str());
    if (c["found"].get<bool>()) {
      EXPECT_TRUE(reason.find("below") != std::string::npos ||
                  reason.find("degenerate") != std::string::npos)
          << reason;
    }
  }
  // The layers are not mixed: the joint layers hold the before session alone, the after one has
  // its own bundle. Each map is crisp (the bag issue's bar for a real map: median below 1.5
  // cells).
  EXPECT_FALSE(fs::exists(out / "trajectory.session1.tum"));
  ASSERT_TRUE(fs::exists(out / "sessions/1/grid.yaml"));
  const Json own_before = Crispness(out / "grid.yaml", out / "trajectory.tum", out / "work/log");
  const Json own_after = Crispness(out / "sessions/1/grid.yaml", out / "sessions/1/trajectory.tum",
                                   out / "sessions/1/work/log");
  for (const auto& [name, c] : {std::pair{"before", own_before}, std::pair{"after", own_after}}) {
    std::printf("kidnap: %s session's own map: crispness %.3f cells (%.1f %% on occupied cells)\n",
                name, c["median_distance_cells"].get<double>(),
                100.0 * c["on_occupied_share"].get<double>());
    EXPECT_LT(c["median_distance_cells"].get<double>(), 1.5);
  }
  EXPECT_EQ(own_before["scans"], 713);
  EXPECT_EQ(own_after["scans"], 514);
}

}  // namespace
}  // namespace strata::align::test
