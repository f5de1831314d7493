// Issue 24: the full pipeline closes loops with both sensors. One simulated ward log on a route
// other than the bundled one (examples/routes/ward_reversed.json, seed 1, the whole route),
// through the three pipelines as `make map` runs them (pipelines/run.mk):
//  - the full pipeline's trajectory ATE at most the smaller of the laser-only and the RGB-D-only
//    ATE on the same log, and at most 0.03 m; every marker within 10 cm; issue 8's routes;
//  - 10, 50 and 100 false visual loops and as many false laser loops injected into the fused
//    graph's inputs (the loop closers' graphs): the ATE within 1 % of the clean run, and every
//    injected loop rejected or down-weighted, and listed so in merge's loops.json.
// The whole matrix (three routes, seeds 1 to 3) is bench/fusion_matrix.sh.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <numbers>
#include <random>
#include <set>
#include <string>

#include "common/file_io.h"
#include "common/manifest.h"
#include "formats/posegraph/posegraph.h"
#include "tests/fullpipe/bundle_score.h"
#include "tests/support/false_loops.h"
#include "tests/support/testing.h"

namespace strata::fullpipe {
namespace {
namespace fs = std::filesystem;

std::string Q(const fs::path& p) { return "'" + p.string() + "'"; }

void Run(const std::string& command) {
  const testing::CommandResult r = testing::RunCommand(command + " 2>&1 | grep -v Processed");
  ASSERT_EQ(r.exit_code, 0) << command << "\n" << r.output;
}

// The log and the three pipelines on it, made once per process.
const fs::path& Work() {
  static const fs::path dir = [] {
    const fs::path d = testing::ProcessScratchDir("fusion");
    const fs::path bin = testing::ToolPath("sim").parent_path();
    Run(Q(bin / "strata-sim") + " " + Q(testing::SourceDir() / "examples/ward.json") +
        " --route " + Q(testing::SourceDir() / "examples/routes/ward_reversed.json") +
        " --seed 1 --out " + Q(d / "log"));
    for (const std::string& p : {"laser", "rgbd", "full"}) {
      const std::string goal = p == "full" ? "bundle" : p == "laser" ? "laser" : "";
      const fs::path out = d / p;
      Run("cd " + Q(testing::SourceDir()) +
          " && env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make --no-print-directory -f "
          "pipelines/run.mk PIPELINE=" + p + " DATA=" + Q(d / "log") + " BIN=" + Q(bin) +
          " OUT=" + Q(out) + " " +
          (p == "rgbd" ? Q(out / "work/voptimize/manifest.json") : goal));
    }
    return d;
  }();
  return dir;
}

// `clean` (the keyframes and visual loops of strata-loopclose --sensor visual) plus `count` false
// loops between random keyframes at least 10 apart, with random planar relative poses (within
// 10 m, any yaw) and the information of a real visual loop of the same graph.
posegraph::Graph WithFalseVisualLoops(const posegraph::Graph& clean, int count, unsigned seed) {
  posegraph::Graph g = clean;
  std::mt19937 rng(seed);
  std::vector<size_t> like;
  for (size_t k = 0; k < clean.edges.size(); ++k) {
    if (clean.edges[k].kind == posegraph::EdgeKind::kLoop) like.push_back(k);
  }
  std::uniform_int_distribution<size_t> node(0, clean.nodes.size() - 1), pick(0, like.size() - 1);
  std::uniform_real_distribution<double> xy(-10.0, 10.0), yaw(-std::numbers::pi, std::numbers::pi);
  for (int added = 0; added < count;) {
    const size_t a = node(rng), b = node(rng);
    if (a + 10 > b) continue;
    posegraph::Edge e = clean.edges[like[pick(rng)]];
    e.from = clean.nodes[a].id;
    e.to = clean.nodes[b].id;
    e.measurement3 = Eigen::Isometry3d::Identity();
    e.measurement3.linear() = Eigen::AngleAxisd(yaw(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    e.measurement3.translation() = Eigen::Vector3d(xy(rng), xy(rng), 0.0);
    g.edges.push_back(e);
    ++added;
  }
  return g;
}

// A loop closer's output folder with `graph` instead of its own (its loops.json kept).
void WriteLike(const fs::path& original, const posegraph::Graph& graph, const fs::path& dir) {
  fs::create_directories(dir);
  fs::copy_file(original / "loops.json", dir / "loops.json");
  Manifest m;
  m.tool = "fusion_test";
  m.tool_version = "0";
  m.AddFile(dir, "loop_audit", "loops.json");
  posegraph::WriteGraphFolder(dir, graph, m);
}

// strata-merge then strata-optimize --robust dcs (full.mk's) on the given loop closers' folders:
// the ATE against the truth.
double FusedAte(const fs::path& laser, const fs::path& visual, const fs::path& out) {
  const fs::path& w = Work();
  const fs::path bin = testing::ToolPath("merge").parent_path();
  Run(Q(bin / "strata-merge") + " " + Q(laser) + " " + Q(w / "full/work/extract") + " " +
      Q(w / "log") + " --visual-loops " + Q(visual) + " --out " + Q(out / "merge"));
  Run(Q(bin / "strata-optimize") + " " + Q(out / "merge") + " --robust dcs --out " +
      Q(out / "optimize"));
  return AteRmse(out / "optimize/trajectory.tum", w / "log/truth/trajectory.tum");
}

void CheckRoute() {
  const fs::path& w = Work();
  const fs::path truth = w / "log/truth";
  const double laser = AteRmse(w / "laser/work/rasterize/trajectory.tum", truth / "trajectory.tum");
  const double rgbd = AteRmse(w / "rgbd/work/voptimize/trajectory.tum", truth / "trajectory.tum");
  const BundleScore s = ScoreBundle(w / "full", truth);
  std::printf(
      "ward reversed, seed 1: ATE full %.4f m, laser %.4f m, RGB-D %.4f m; markers %d of %d "
      "within 10 cm (worst %.3f m); routes %d, worst excess %+.2f %%, least clearance %.3f m\n",
      s.ate_rmse_m, laser, rgbd, s.markers_within, s.markers_truth, s.marker_error_worst_m,
      s.routed, 100 * s.worst_length_excess, s.min_clearance_m);
  EXPECT_LE(s.ate_rmse_m, std::min(laser, rgbd));
  EXPECT_LE(s.ate_rmse_m, 0.03);
  EXPECT_EQ(s.markers_truth, 5);
  EXPECT_EQ(s.markers_within, 5);
  EXPECT_EQ(s.markers_spurious, 0);
  // Issue 8's bounds (tests/e2e/thresholds.json "sim_route").
  const Json th = ReadJsonFile(testing::SourceDir() / "tests/e2e/thresholds.json").at("sim_route");
  EXPECT_GE(s.routed, th.at("markers_routed_min").at("value").get<int>());
  EXPECT_LE(s.worst_length_excess, th.at("length_excess_max").at("value").get<double>());
  EXPECT_GE(s.min_clearance_m, th.at("clearance_true_grid_m_min").at("value").get<double>());
  // The bundle's loops.json is the fused audit: both sensors' loops.
  const Json audit = ReadJsonFile(w / "full/loops.json");
  EXPECT_EQ(audit.at("version"), 2);
  EXPECT_GT(audit.at("visual").at("kept").get<int>(), 0);
  EXPECT_GT(audit.at("laser").at("kept").get<int>(), 0);
}

void CheckFalseLoops(int count, double clean) {
  SCOPED_TRACE(std::to_string(count) + " false loops of each sensor");
  const fs::path& w = Work();
  const fs::path laser_dir = w / "full/work/loopclose", visual_dir = w / "full/work/vloopclose";
  const posegraph::Graph laser = posegraph::ReadGraphFolder(laser_dir);
  const posegraph::Graph visual = posegraph::ReadGraphFolder(visual_dir);
  const fs::path scratch = w / ("false-" + std::to_string(count));
  const posegraph::Graph noisy_laser = testing::WithFalseLoops(laser, count, 3000 + count);
  const posegraph::Graph noisy_visual = WithFalseVisualLoops(visual, count, 4000 + count);
  WriteLike(laser_dir, noisy_laser, scratch / "laser");
  WriteLike(visual_dir, noisy_visual, scratch / "visual");
  const double ate = FusedAte(scratch / "laser", scratch / "visual", scratch);

  // Every injected loop is in loops.json, rejected or down-weighted.
  std::set<std::tuple<std::string, int64_t, int64_t>> injected;
  for (size_t k = laser.edges.size(); k < noisy_laser.edges.size(); ++k)
    injected.insert({"laser", noisy_laser.edges[k].from, noisy_laser.edges[k].to});
  for (size_t k = visual.edges.size(); k < noisy_visual.edges.size(); ++k)
    injected.insert({"visual", noisy_visual.edges[k].from, noisy_visual.edges[k].to});
  const Json audit = ReadJsonFile(scratch / "merge/loops.json");
  int listed = 0, rejected = 0, down_weighted = 0, kept = 0;
  for (const Json& c : audit.at("candidates")) {
    if (!c.contains("source")) continue;  // the loop closers' own candidates
    const auto key = std::make_tuple(c.at("sensor").get<std::string>(), c.at("from").get<int64_t>(),
                                     c.at("to").get<int64_t>());
    if (!injected.count(key)) continue;
    ++listed;
    const std::string outcome = c.at("fusion").at("outcome");
    rejected += outcome == "rejected";
    down_weighted += outcome == "down-weighted";
    kept += outcome == "kept";
    EXPECT_FALSE(c.at("accepted").get<bool>()) << c.dump();
  }
  std::printf(
      "ward reversed + %d false visual and %d false laser loops: %d listed, %d rejected by the "
      "other sensor, %d down-weighted, %d kept; ATE clean %.4f m, with them %.4f m (%+.2f %%)\n",
      count, count, listed, rejected, down_weighted, kept, clean, ate, 100 * (ate / clean - 1));
  EXPECT_EQ(listed, 2 * count);
  EXPECT_EQ(rejected + down_weighted, 2 * count);
  EXPECT_EQ(kept, 0);
  EXPECT_NEAR(ate, clean, 0.01 * clean);
}

// One test (one process, one set of pipeline runs: the three take minutes).
TEST(Fusion, ReversedRouteBothSensorsLoops) {
  CheckRoute();
  const fs::path& w = Work();
  const double clean =
      FusedAte(w / "full/work/loopclose", w / "full/work/vloopclose", w / "clean");
  // The clean fused graph is the pipeline's own (same stages, same options).
  EXPECT_NEAR(clean, AteRmse(w / "full/trajectory.tum", w / "log/truth/trajectory.tum"), 1e-9);
  for (int count : {10, 50, 100}) CheckFalseLoops(count, clean);
}

}  // namespace
}  // namespace strata::fullpipe
