// Acceptance 3 of issue 17: the Intel corrected log and the MIT-CSAIL raw log each cut in two
// halves (strata-import cut), the second re-based to a random pose (its start withheld); each half
// through the laser pipeline, strata-align, strata-optimize on the joint graph, strata-rasterize
// over both halves; the merged trajectory scored with the metrics the whole log gets
// (stages/rasterize/laser_pipeline_test.cc), beside the whole log's own run.
//
// Asserted: the second half is aligned, by the transform the reference implies, and the merged
// trajectory covers every scan of the whole log. The scores are printed beside the whole log's;
// the whole log's own bars are not asserted on the merged halves (the halves lose the odometry
// between them, which the whole log has): see the figures in the closing note.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include <gtest/gtest.h>

#include "common/manifest.h"
#include "formats/grid/grid.h"
#include "formats/log/log.h"
#include "stages/eval/corrected.h"
#include "tests/align/align_support.h"

namespace strata::align::test {
namespace {

void Sh(const std::string& command) {
  const auto r = RunCommand(command + " 2>&1");
  ASSERT_EQ(r.exit_code, 0) << command << "\n" << r.output;
}

Pose2 ToPose2(const Eigen::Isometry3d& t) {
  return {t.translation().x(), t.translation().y(), std::atan2(t.linear()(1, 0), t.linear()(0, 0))};
}

void Rasterize(const fs::path& poses, const std::vector<fs::path>& logs, const fs::path& out) {
  std::string cmd = ShellQuoted(ToolPath("rasterize")) + " " + ShellQuoted(poses);
  for (const fs::path& log : logs) cmd += " " + ShellQuoted(log);
  Sh(cmd + " --out " + ShellQuoted(out));
}

struct Halves {
  fs::path whole, a, b;
  Json audit;
  trajectory::Trajectory whole_dense;   // the whole log's run, a pose per scan
  trajectory::Trajectory merged_dense;  // both halves after the joint optimisation, a pose per
                                        // scan of the whole log (the halves' stamps are its own)
  trajectory::Trajectory own_a, own_b;  // each half's own run, a pose per scan of the half
};

// The whole log (work/whole/log, already imported) through the pipeline, cut at the middle of
// its scans' time span into a/ and b/ (b re-based from `seed`), both through the pipeline,
// aligned, the joint graph optimised and rasterised over both halves.
Halves CutAlignMerge(const fs::path& work, uint64_t seed) {
  Halves h;
  h.whole = work / "whole";
  h.a = work / "a";
  h.b = work / "b";
  RunLaserPipeline(h.whole);
  Rasterize(h.whole / "optimize", {h.whole / "log"}, h.whole / "rasterize");
  h.whole_dense = trajectory::ReadTum(h.whole / "rasterize/trajectory.tum");
  const std::vector<log::LaserScan> scans = log::LogReader(h.whole / "log").ReadScans();
  const double middle = 0.5 * (scans.front().stamp + scans.back().stamp);
  char window[64];
  std::snprintf(window, sizeof window, "%.6f", middle);
  const std::string cut = ShellQuoted(ToolPath("import")) + " cut " + ShellQuoted(h.whole / "log");
  Sh(cut + " --to " + window + " --out " + ShellQuoted(h.a / "log"));
  Sh(cut + " --from " + window + " --rebase-seed " + std::to_string(seed) + " --out " +
     ShellQuoted(h.b / "log"));
  for (const fs::path& half : {h.a, h.b}) {
    RunLaserPipeline(half);
    Rasterize(half / "optimize", {half / "log"}, half / "rasterize");
  }
  h.own_a = trajectory::ReadTum(h.a / "rasterize/trajectory.tum");
  h.own_b = trajectory::ReadTum(h.b / "rasterize/trajectory.tum");
  const auto r = RunAlign({h.a, h.b}, work / "joint", "--threads 2");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  h.audit = ReadJsonFile(work / "joint/align.json");
  if (!h.audit["sessions"][1]["aligned"].get<bool>()) return h;
  Sh(ShellQuoted(ToolPath("optimize")) + " " + ShellQuoted(work / "joint") + " --out " +
     ShellQuoted(work / "joint_opt"));
  Rasterize(work / "joint_opt", {h.a / "log", h.b / "log"}, work / "merged");
  h.merged_dense = trajectory::ReadTum(work / "merged/trajectory.tum");
  Append(&h.merged_dense, trajectory::ReadTum(work / "merged/trajectory.session1.tum"));
  std::sort(h.merged_dense.begin(), h.merged_dense.end(),
            [](const auto& x, const auto& y) { return x.stamp < y.stamp; });
  return h;
}

void PrintAudit(const char* name, const Json& audit) {
  const Json& b = audit["sessions"][1];
  std::printf("%s: second half %s: %s\n", name,
              b["aligned"].get<bool>() ? "aligned" : "not aligned",
              b["reason"].get<std::string>().c_str());
  if (b.contains("map_from_session")) {
    std::printf("%s: map_from_b (%.4f, %.4f, %.5f), %d inter-session edges\n", name,
                b["map_from_session"]["x"].get<double>(), b["map_from_session"]["y"].get<double>(),
                b["map_from_session"]["yaw"].get<double>(), b["inter_session_edges"].get<int>());
  }
}

// The heading error of `estimate` against `reference` (poses of equal stamps) after the
// alignment `reference_from_estimate`, RMS, radians.
double HeadingRmse(const trajectory::Trajectory& estimate, const trajectory::Trajectory& reference,
                   const Eigen::Isometry3d& reference_from_estimate) {
  std::map<double, const Eigen::Isometry3d*> by_stamp;
  for (const auto& p : reference) by_stamp[p.stamp] = &p.pose;
  double sum = 0.0;
  size_t n = 0;
  for (const auto& p : estimate) {
    const auto it = by_stamp.find(p.stamp);
    if (it == by_stamp.end()) continue;
    const double e =
        NormalizeAngle(ToPose2(reference_from_estimate * p.pose).yaw - ToPose2(*it->second).yaw);
    sum += e * e;
    ++n;
  }
  return n == 0 ? 0.0 : std::sqrt(sum / n);
}

// The transform found against the one the reference implies (each half's own run fitted onto
// the reference trajectory). The reference implies it only as precisely as each half's own map
// fits the reference: the bound is the two halves' ATE (and heading RMS) summed. A session
// placed at the wrong place of the building is off by far more.
void ExpectTransformAsTheReferenceImplies(const char* name, const Halves& h,
                                          const trajectory::Trajectory& reference) {
  const eval::AteOptions exact{.sim3 = false, .max_dt = 1e-6};
  const eval::AteResult a = eval::ComputeAte(h.own_a, reference, exact);
  const eval::AteResult b = eval::ComputeAte(h.own_b, reference, exact);
  const Pose2 expected = ToPose2(a.reference_from_estimate.inverse() * b.reference_from_estimate);
  const Json& x = h.audit["sessions"][1]["map_from_session"];
  const double dt =
      std::hypot(x["x"].get<double>() - expected.x, x["y"].get<double>() - expected.y);
  const double dyaw = std::abs(NormalizeAngle(x["yaw"].get<double>() - expected.yaw));
  const double bound_m = a.translation_m.rmse + b.translation_m.rmse;
  const double bound_rad = HeadingRmse(h.own_a, reference, a.reference_from_estimate) +
                           HeadingRmse(h.own_b, reference, b.reference_from_estimate);
  std::printf(
      "%s: map_from_b implied by the reference (%.4f, %.4f, %.5f): %.4f m, %.5f rad off (the "
      "halves' own fit to the reference: %.4f m, %.5f rad)\n",
      name, expected.x, expected.y, expected.yaw, dt, dyaw, bound_m, bound_rad);
  EXPECT_LT(dt, bound_m);
  EXPECT_LT(dyaw, bound_rad);
}

// `estimate` moved onto `reference` by their ATE alignment (planar part), rasterised with `log`
// into `out`, against `reference_grid` (as the whole-log test scores its grid).
eval::GridAgreement GridAgainst(const trajectory::Trajectory& estimate,
                                const trajectory::Trajectory& reference, const fs::path& log,
                                const grid::OccupancyGrid& reference_grid, const fs::path& out) {
  const Pose2 a = ToPose2(eval::ComputeAte(estimate, reference, {.sim3 = false, .max_dt = 1e-6})
                              .reference_from_estimate);
  Eigen::Isometry3d planar = Eigen::Isometry3d::Identity();
  planar.linear() = Eigen::AngleAxisd(a.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  planar.translation() = Eigen::Vector3d(a.x, a.y, 0.0);
  trajectory::Trajectory moved = estimate;
  for (auto& p : moved) p.pose = planar * p.pose;
  trajectory::WriteTum(out.string() + ".tum", moved);
  Rasterize(out.string() + ".tum", {log}, out);
  return eval::CompareGrids(grid::ReadMap(out / "grid.yaml"), reference_grid, 1);
}

TEST(AlignCarmen, IntelHalvesMergeAsTheWholeLogMaps) {
  STRATA_DATA_OR_SKIP(log, "carmen/corrected/intel-corrected.log.gz");
  STRATA_DATA_OR_SKIP(relations_file, "carmen/intel/intel.relations");
  const fs::path work = testing::ScratchDir();
  // As the whole-log test imports it (stages/rasterize/laser_pipeline_test.cc).
  Sh(ShellQuoted(ToolPath("import")) + " carmen " + ShellQuoted(log) +
     " --unordered-stamps drop --time-offset 976052857.337 --odometry synthetic --out " +
     ShellQuoted(work / "whole/log"));
  const Halves h = CutAlignMerge(work, 17);
  PrintAudit("intel", h.audit);
  ASSERT_TRUE(h.audit["sessions"][1]["aligned"].get<bool>());
  const trajectory::Trajectory truth = trajectory::ReadTum(h.whole / "log/groundtruth.tum");
  ExpectTransformAsTheReferenceImplies("intel", h, truth);
  ASSERT_EQ(h.merged_dense.size(), h.whole_dense.size());

  const eval::AteOptions exact{.sim3 = false, .max_dt = 1e-6};
  const eval::AteResult ate_merged = eval::ComputeAte(h.merged_dense, truth, exact);
  const eval::AteResult ate_whole = eval::ComputeAte(h.whole_dense, truth, exact);
  const double ate_a = eval::ComputeAte(h.own_a, truth, exact).translation_m.rmse;
  const double ate_b = eval::ComputeAte(h.own_b, truth, exact).translation_m.rmse;
  const std::vector<eval::Relation> rel = eval::ReadRelations(relations_file);
  const eval::RelationsResult r_merged = eval::ScoreRelations(h.merged_dense, rel, {.max_dt = 0.1});
  const eval::RelationsResult r_whole = eval::ScoreRelations(h.whole_dense, rel, {.max_dt = 0.1});
  const eval::RelationsResult r_corrected = eval::ScoreRelations(truth, rel, {.max_dt = 0.1});
  Rasterize(h.whole / "log/groundtruth.tum", {h.whole / "log"}, work / "truth");
  const grid::OccupancyGrid truth_grid = grid::ReadMap(work / "truth/grid.yaml");
  const eval::GridAgreement g_merged =
      GridAgainst(h.merged_dense, truth, h.whole / "log", truth_grid, work / "merged_aligned");
  const eval::GridAgreement g_whole =
      GridAgainst(h.whole_dense, truth, h.whole / "log", truth_grid, work / "whole_aligned");
  std::printf(
      "intel: ATE vs corrected (%zu poses): merged halves %.4f m, whole log %.4f m (its bar: "
      "0.06 m); halves alone %.4f m, %.4f m\n",
      ate_merged.translation_m.count, ate_merged.translation_m.rmse, ate_whole.translation_m.rmse,
      ate_a, ate_b);
  std::printf(
      "intel: relations (%zu): merged halves %.4f m %.3f deg, whole log %.4f m %.3f deg (its bar: "
      "no worse than the corrected poses), the corrected poses %.4f m %.3f deg\n",
      r_merged.matched, r_merged.translation_m.mean, r_merged.rotation_deg.mean,
      r_whole.translation_m.mean, r_whole.rotation_deg.mean, r_corrected.translation_m.mean,
      r_corrected.rotation_deg.mean);
  std::printf(
      "intel: grid agreement with the corrected poses' grid: merged halves %.4f (occupied recall "
      "%.3f), whole log %.4f (%.3f) (its bar: 0.98, 0.97)\n",
      g_merged.agreement, g_merged.occupied_recall, g_whole.agreement, g_whole.occupied_recall);
  EXPECT_EQ(ate_merged.translation_m.count, truth.size());
  EXPECT_EQ(r_merged.matched, 193u);
}

TEST(AlignCarmen, MitCsailHalvesAgainstTheWholeLogRun) {
  STRATA_DATA_OR_SKIP(clf, "carmen/mit-csail/mit-csail.clf");
  STRATA_DATA_OR_SKIP(corrected, "carmen/corrected/csail-corrected.log.gz");
  const fs::path work = testing::ScratchDir();
  Sh(ShellQuoted(ToolPath("import")) + " carmen " + ShellQuoted(clf) + " --out " +
     ShellQuoted(work / "whole/log"));
  const Halves h = CutAlignMerge(work, 23);
  PrintAudit("mit-csail", h.audit);
  ASSERT_TRUE(h.audit["sessions"][1]["aligned"].get<bool>());
  ExpectTransformAsTheReferenceImplies("mit-csail", h, h.whole_dense);
  ASSERT_EQ(h.merged_dense.size(), h.whole_dense.size());
  // ATE between the two trajectories (the merged one fitted onto the whole log's run) and the
  // grid agreement: the merged trajectory moved onto the whole run's frame and rasterised with
  // the whole log, against the whole run's grid (the same rasteriser, the same scans).
  const eval::AteResult between =
      eval::ComputeAte(h.merged_dense, h.whole_dense, {.sim3 = false, .max_dt = 1e-6});
  const eval::GridAgreement agreement =
      GridAgainst(h.merged_dense, h.whole_dense, h.whole / "log",
                  grid::ReadMap(h.whole / "rasterize/grid.yaml"), work / "merged_moved");
  // Beside: both against the corrected CSAIL log of the same recording (406 scans), as the
  // whole-log test scores it.
  Sh(ShellQuoted(ToolPath("import")) + " carmen " + ShellQuoted(corrected) +
     " --restamp 0.2 --odometry synthetic --out " + ShellQuoted(work / "corrected"));
  Rasterize(work / "corrected/groundtruth.tum", {work / "corrected"}, work / "corrected_grid");
  const log::LogReader raw(h.whole / "log"), reference(work / "corrected");
  const grid::OccupancyGrid corrected_grid = grid::ReadMap(work / "corrected_grid/grid.yaml");
  const grid::OccupancyGrid merged_grid = grid::ReadMap(work / "merged/grid.yaml");
  const grid::OccupancyGrid whole_grid = grid::ReadMap(h.whole / "rasterize/grid.yaml");
  const eval::CorrectedScore c_merged =
      eval::ScoreAgainstCorrected(h.merged_dense, raw, reference, &merged_grid, &corrected_grid);
  const eval::CorrectedScore c_whole =
      eval::ScoreAgainstCorrected(h.whole_dense, raw, reference, &whole_grid, &corrected_grid);
  const eval::CorrectedScore c_a = eval::ScoreAgainstCorrected(h.own_a, raw, reference);
  const eval::CorrectedScore c_b = eval::ScoreAgainstCorrected(h.own_b, raw, reference);
  std::printf(
      "mit-csail: merged halves against the whole-log run: ATE %.4f m (%zu poses), grid "
      "agreement %.4f (occupied IoU %.3f)\n",
      between.translation_m.rmse, between.translation_m.count, agreement.agreement,
      agreement.occupied_iou);
  std::printf(
      "mit-csail: against the corrected log (%zu scans): ATE merged halves %.4f m, whole log "
      "%.4f m (its bar: 1.05 m); halves alone %.4f m (%zu scans), %.4f m (%zu scans); grid "
      "agreement merged halves %.4f, whole log %.4f (its bar: 0.935)\n",
      c_merged.scored, c_merged.ate.translation_m.rmse, c_whole.ate.translation_m.rmse,
      c_a.ate.translation_m.rmse, c_a.scored, c_b.ate.translation_m.rmse, c_b.scored,
      c_merged.grid->agreement, c_whole.grid->agreement);
  EXPECT_EQ(between.translation_m.count, h.whole_dense.size());
  EXPECT_EQ(c_merged.scored, 406u);
}

}  // namespace
}  // namespace strata::align::test
