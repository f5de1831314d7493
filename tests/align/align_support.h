#pragma once
// Helpers of the alignment tests: one session through the laser front end and back end (as
// pipelines/laser.mk runs it), strata-align over several, and the scores of a joint graph's
// trajectory (each session's nodes, split by their joint id, against that session's truth).
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "formats/posegraph/posegraph.h"
#include "formats/trajectory/tum.h"
#include "stages/align/align.h"
#include "stages/eval/eval.h"
#include "tests/support/testing.h"

namespace strata::align::test {

namespace fs = std::filesystem;
using ::strata::testing::RunCommand;
using ::strata::testing::ShellQuoted;
using ::strata::testing::ToolPath;

// match -> loopclose -> optimize on the log in `dir`/log, as pipelines/laser.mk does; returns
// `dir`/optimize. Fails the test (fatal) when a tool fails.
inline fs::path RunLaserPipeline(const fs::path& dir) {
  const fs::path log = dir / "log";
  const std::vector<std::string> steps = {
      ShellQuoted(ToolPath("match")) + " " + ShellQuoted(log) + " --sensor laser --out " +
          ShellQuoted(dir / "match"),
      ShellQuoted(ToolPath("loopclose")) + " " + ShellQuoted(dir / "match") + " " +
          ShellQuoted(log) + " --sensor laser --out " + ShellQuoted(dir / "loopclose"),
      ShellQuoted(ToolPath("optimize")) + " " + ShellQuoted(dir / "loopclose") + " --out " +
          ShellQuoted(dir / "optimize")};
  for (const std::string& step : steps) {
    const auto r = RunCommand(step);
    EXPECT_EQ(r.exit_code, 0) << step << "\n" << r.output;
    if (r.exit_code != 0) return {};
  }
  return dir / "optimize";
}

// strata-sim WORLD [--route ROUTE] --seed SEED --max-duration S --no-rgbd, then the pipeline.
inline fs::path SimulatedSession(const fs::path& dir, const fs::path& world, const fs::path& route,
                                 int seed, double max_duration_s) {
  std::string cmd = ShellQuoted(ToolPath("sim")) + " " + ShellQuoted(world) + " --seed " +
                    std::to_string(seed) + " --no-rgbd --max-duration " +
                    std::to_string(max_duration_s) + " --out " + ShellQuoted(dir / "log");
  if (!route.empty()) cmd += " --route " + ShellQuoted(route);
  const auto r = RunCommand(cmd);
  EXPECT_EQ(r.exit_code, 0) << cmd << "\n" << r.output;
  if (r.exit_code != 0) return {};
  return RunLaserPipeline(dir);
}

inline testing::CommandResult RunAlign(const std::vector<fs::path>& sessions, const fs::path& out,
                                       const std::string& extra = "") {
  std::string cmd = ShellQuoted(ToolPath("align"));
  for (const fs::path& s : sessions) {
    cmd += " --session " + ShellQuoted(s / "log") + " " + ShellQuoted(s / "optimize");
  }
  return RunCommand(cmd + " " + extra + " --out " + ShellQuoted(out));
}

// The nodes of session `session` in a joint graph as a trajectory (stamps of the nodes, shifted
// by `stamp_offset` so that several sessions' trajectories can be scored together).
inline trajectory::Trajectory SessionTrajectory(const posegraph::Graph& joint, int session,
                                                double stamp_offset = 0.0) {
  trajectory::Trajectory t;
  std::vector<const posegraph::Node*> nodes;
  for (const auto& n : joint.nodes) {
    if (n.id / kSessionIdStride == session && n.stamp) nodes.push_back(&n);
  }
  std::sort(nodes.begin(), nodes.end(), [](auto* a, auto* b) { return a->id < b->id; });
  for (const auto* n : nodes) {
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.translation() = Eigen::Vector3d(n->pose2.x, n->pose2.y, 0.0);
    p.linear() = Eigen::AngleAxisd(n->pose2.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    t.push_back({*n->stamp + stamp_offset, p});
  }
  return t;
}

inline trajectory::Trajectory Shifted(trajectory::Trajectory t, double offset) {
  for (auto& p : t) p.stamp += offset;
  return t;
}

inline void Append(trajectory::Trajectory* a, const trajectory::Trajectory& b) {
  a->insert(a->end(), b.begin(), b.end());
}

// Stamps of session k are shifted by k * kStampShift when trajectories are pooled.
inline constexpr double kStampShift = 1e5;

}  // namespace strata::align::test
