// Acceptance 1 of issue 17 at the graph level: two simulated ward sessions with different seeds,
// the second starting in another room (the Office, which the first never enters) and turned; the
// second is aligned with no initial guess, and after strata-optimize on the joint graph the merged
// trajectory scores against the truth as the sessions do alone.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "common/file_io.h"
#include "common/manifest.h"
#include "tests/align/align_support.h"

namespace strata::align::test {
namespace {

Pose2 ToPose2(const Eigen::Isometry3d& t) {
  return {t.translation().x(), t.translation().y(), std::atan2(t.linear()(1, 0), t.linear()(0, 0))};
}

TEST(AlignWard, SecondSessionFromAnotherRoomTurnedIsAligned) {
  const fs::path dir = testing::ScratchDir();
  const fs::path world = testing::SourceDir() / "examples/ward.json";
  const fs::path a = dir / "a", b = dir / "b";
  ASSERT_FALSE(SimulatedSession(a, world, "", 1, 130).empty());
  ASSERT_FALSE(SimulatedSession(
                   b, world, testing::SourceDir() / "examples/routes/ward_from_office.json", 2, 130)
                   .empty());
  const auto r = RunAlign({a, b}, dir / "joint", "--threads 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json audit = ReadJsonFile(dir / "joint/align.json");
  ASSERT_EQ(audit["format"], "strata.align");
  ASSERT_TRUE(audit["sessions"][1]["aligned"].get<bool>()) << audit["sessions"][1].dump(2);

  // The transform against the one the truth implies: each session's own trajectory fitted onto
  // its truth gives world_from_session; map_from_b = world_from_a^-1 * world_from_b.
  const eval::AteOptions ate_options;
  const trajectory::Trajectory truth_a = trajectory::ReadTum(a / "log/groundtruth.tum");
  const trajectory::Trajectory truth_b = trajectory::ReadTum(b / "log/groundtruth.tum");
  const trajectory::Trajectory own_a =
      SessionTrajectory(posegraph::ReadGraphFolder(a / "optimize"), 0);
  const trajectory::Trajectory own_b =
      SessionTrajectory(posegraph::ReadGraphFolder(b / "optimize"), 0);
  const eval::AteResult ate_a = eval::ComputeAte(own_a, truth_a, ate_options);
  const eval::AteResult ate_b = eval::ComputeAte(own_b, truth_b, ate_options);
  const Pose2 expected =
      ToPose2(ate_a.reference_from_estimate.inverse() * ate_b.reference_from_estimate);
  const Json& found = audit["sessions"][1]["map_from_session"];
  const Pose2 x{found["x"].get<double>(), found["y"].get<double>(), found["yaw"].get<double>()};
  std::printf("map_from_b found (%.4f, %.4f, %.5f), from the truth (%.4f, %.4f, %.5f)\n", x.x, x.y,
              x.yaw, expected.x, expected.y, expected.yaw);
  EXPECT_LT((x.translation() - expected.translation()).norm(), 0.05);
  EXPECT_LT(std::abs(NormalizeAngle(x.yaw - expected.yaw)), 0.01);
  EXPECT_GE(audit["sessions"][1]["inter_session_edges"].get<int>(), 3);

  // The joint graph through the back end, as any graph.
  const auto opt = RunCommand(ShellQuoted(ToolPath("optimize")) + " " + ShellQuoted(dir / "joint") +
                              " --out " + ShellQuoted(dir / "joint_opt"));
  ASSERT_EQ(opt.exit_code, 0) << opt.output;
  const posegraph::Graph merged = posegraph::ReadGraphFolder(dir / "joint_opt");
  trajectory::Trajectory merged_t = SessionTrajectory(merged, 0);
  Append(&merged_t, SessionTrajectory(merged, 1, kStampShift));
  trajectory::Trajectory truth = truth_a;
  Append(&truth, Shifted(truth_b, kStampShift));
  const eval::AteResult ate = eval::ComputeAte(merged_t, truth, ate_options);
  // The single sessions' errors pooled: the merged ATE a perfect transform would give.
  const double na = double(ate_a.translation_m.count), nb = double(ate_b.translation_m.count);
  const double pooled = std::sqrt(
      (na * std::pow(ate_a.translation_m.rmse, 2) + nb * std::pow(ate_b.translation_m.rmse, 2)) /
      (na + nb));
  std::printf("ATE: session a %.4f m, session b %.4f m, pooled %.4f m; merged %.4f m (%zu poses)\n",
              ate_a.translation_m.rmse, ate_b.translation_m.rmse, pooled, ate.translation_m.rmse,
              ate.translation_m.count);
  EXPECT_EQ(ate.translation_m.count, ate_a.translation_m.count + ate_b.translation_m.count);
  EXPECT_LE(ate.translation_m.rmse, pooled + 0.01);

  // Determinism: one thread gives the same bytes.
  const auto r1 = RunAlign({a, b}, dir / "joint1", "--threads 1");
  ASSERT_EQ(r1.exit_code, 0) << r1.output;
  for (const char* f : {"align.json", "graph.pgr", "manifest.json"}) {
    EXPECT_EQ(ReadFileBytes(dir / "joint" / f), ReadFileBytes(dir / "joint1" / f)) << f;
  }
}

}  // namespace
}  // namespace strata::align::test
