// The regression suite (issue 7): the whole pipeline runs once per input, as `make map` runs it
// (pipelines/run.mk), and its accuracy figures are asserted against the reviewed thresholds in
// tests/e2e/thresholds.json. Each run's figures are printed and written to
// e2e_<input>_figures.json in the test's working folder (the build tree).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>
#include <string>

#include "common/file_io.h"
#include "common/manifest.h"
#include "formats/grid/grid.h"
#include "formats/markers/markers.h"
#include "formats/trajectory/tum.h"
#include "stages/eval/eval.h"
#include "tests/support/testing.h"

namespace fs = std::filesystem;
using strata::Json;
using strata::testing::RunCommand;

namespace {

Json Thresholds() {
  return strata::ReadJsonFile(strata::testing::SourceDir() / "tests/e2e/thresholds.json");
}
double Limit(const Json& section, const std::string& key) {
  EXPECT_TRUE(section.contains(key)) << "thresholds.json lacks " << key;
  return section.contains(key) ? section.at(key).at("value").get<double>() : 0.0;
}

// Runs pipelines/run.mk from the source tree: `goal` with `vars`, `jobs` parallel jobs.
double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

void RunPipeline(const fs::path& out, const std::string& vars, const std::string& goal, int jobs) {
  const std::string bin = strata::testing::ToolPath("x").parent_path().string();
  const std::string cmd = "cd '" + strata::testing::SourceDir().string() +
                          "' && make --no-print-directory -j" + std::to_string(jobs) +
                          " -f pipelines/run.mk BIN='" + bin + "' OUT='" + out.string() + "' " +
                          vars + " " + goal;
  const auto r = RunCommand(cmd);
  ASSERT_EQ(r.exit_code, 0) << cmd << "\n" << r.output;
}

// strata-eval ate EST GT, read back from its metrics.json.
Json EvalAte(const fs::path& est, const fs::path& gt, const fs::path& dir) {
  const std::string cmd = "'" + strata::testing::ToolPath("eval").string() + "' ate '" +
                          est.string() + "' '" + gt.string() + "' --out '" + dir.string() + "'";
  const auto r = RunCommand(cmd);
  EXPECT_EQ(r.exit_code, 0) << cmd << "\n" << r.output;
  return strata::ReadJsonFile(dir / "metrics.json");
}

// SHA-256 of every regular file directly in `dir` (the bundle; work/ is a folder, so skipped).
std::map<std::string, std::string> HashFiles(const fs::path& dir) {
  std::map<std::string, std::string> hashes;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.is_regular_file()) hashes[e.path().filename().string()] = strata::Sha256OfFile(e.path());
  }
  return hashes;
}

// Every layer and file the bundle's manifest lists exists with the SHA-256 it states.
void CheckBundleManifest(const fs::path& out, const std::set<std::string>& required_layers) {
  const Json m = strata::ReadJsonFile(out / "manifest.json");
  ASSERT_EQ(m.at("format"), "strata.bundle");
  ASSERT_EQ(m.at("version"), 1);
  std::set<std::string> layers;
  for (const Json& l : m.at("layers")) {
    const fs::path file = out / l.at("file").get<std::string>();
    layers.insert(l.at("layer").get<std::string>());
    ASSERT_TRUE(fs::is_regular_file(file)) << file;
    EXPECT_EQ(strata::Sha256OfFile(file), l.at("sha256").get<std::string>()) << file;
  }
  std::set<std::string> listed;
  for (const Json& f : m.at("files")) {
    const fs::path file = out / f.at("path").get<std::string>();
    listed.insert(f.at("path").get<std::string>());
    ASSERT_TRUE(fs::is_regular_file(file)) << file;
    EXPECT_EQ(strata::Sha256OfFile(file), f.at("sha256").get<std::string>()) << file;
  }
  for (const std::string& l : required_layers) EXPECT_TRUE(layers.count(l)) << "no layer " << l;
  // Every file of the bundle but its manifest and the run-dependent files is listed.
  for (const auto& [name, hash] : HashFiles(out)) {
    if (name == "manifest.json" || name == "resources.json" || name == "report.html") continue;
    EXPECT_TRUE(listed.count(name)) << name << " is in the bundle but not in its manifest";
  }
}

// 2D rigid part of `t` (the planar trajectory's alignment): p ↦ R p + c.
struct Rigid2 {
  double c = 1, s = 0, x = 0, y = 0;
  Eigen::Vector2d Apply(const Eigen::Vector2d& p) const {
    return {c * p.x() - s * p.y() + x, s * p.x() + c * p.y() + y};
  }
  Eigen::Vector2d Inverse(const Eigen::Vector2d& q) const {
    const Eigen::Vector2d d(q.x() - x, q.y() - y);
    return {c * d.x() + s * d.y(), -s * d.x() + c * d.y()};
  }
};
Rigid2 Planar(const Eigen::Isometry3d& t) {
  const Eigen::Matrix3d r = t.rotation();
  const double yaw = std::atan2(r(1, 0), r(0, 0));
  return {std::cos(yaw), std::sin(yaw), t.translation().x(), t.translation().y()};
}

struct GridAgreement {
  size_t truth_known = 0, both_known = 0, agree = 0;
  double agreement() const { return both_known ? double(agree) / both_known : 0.0; }
  double coverage() const { return truth_known ? double(both_known) / truth_known : 0.0; }
};
// Issue 2's occupancy agreement: the share of the cells known in both grids that agree (free vs
// occupied), each truth cell looked up in the estimate at its centre moved by the alignment.
GridAgreement Agreement(const strata::grid::OccupancyGrid& truth,
                        const strata::grid::OccupancyGrid& est, const Rigid2& truth_from_est) {
  GridAgreement a;
  for (int y = 0; y < truth.height; ++y) {
    for (int x = 0; x < truth.width; ++x) {
      const int8_t t = truth.at(x, y);
      if (t < 0) continue;
      ++a.truth_known;
      const Eigen::Vector2d pt =
          truth.origin_m + truth.resolution_m * Eigen::Vector2d(x + 0.5, y + 0.5);
      const Eigen::Vector2d pe = (truth_from_est.Inverse(pt) - est.origin_m) / est.resolution_m;
      const int ex = static_cast<int>(std::floor(pe.x())),
                ey = static_cast<int>(std::floor(pe.y()));
      if (ex < 0 || ey < 0 || ex >= est.width || ey >= est.height) continue;
      const int8_t e = est.at(ex, ey);
      if (e < 0) continue;
      ++a.both_known;
      if ((t >= 50) == (e >= 50)) ++a.agree;
    }
  }
  return a;
}

void WriteFigures(const std::string& input, const Json& figures) {
  std::printf("e2e figures (%s): %s\n", input.c_str(), figures.dump(2).c_str());
  strata::WriteJsonFile(fs::current_path() / ("e2e_" + input + "_figures.json"), figures);
}

// The bundled simulated log (examples/ward.json, seed 1, the default duration): the full
// pipeline with -j1, its figures against the log's truth, then a second run with -j2 that must
// give byte-identical bundle files (all but resources.json and report.html).
TEST(E2E, SimulatedWardFullPipelineAccurateAndDeterministic) {
  const Json th = Thresholds().at("sim");
  const fs::path root = strata::testing::ScratchDir();
  const std::string vars =
      "DATA= WORLD='" + (strata::testing::SourceDir() / "examples/ward.json").string() + "' SEED=1";
  // STRATA_E2E_RUNS=DIR re-scores the runs already in DIR/j1 and DIR/j2 instead of making them
  // (to check new thresholds or metrics without waiting for the pipeline).
  const char* runs = std::getenv("STRATA_E2E_RUNS");
  const bool reuse = runs != nullptr && *runs != '\0';
  const fs::path a = (reuse ? fs::path(runs) : root) / "j1";
  const fs::path b = (reuse ? fs::path(runs) : root) / "j2";
  const auto start = std::chrono::steady_clock::now();
  if (!reuse) {
    RunPipeline(a, vars, "log", 1);
    RunPipeline(a, vars + " PIPELINE=full", "bundle", 1);
    if (HasFatalFailure()) return;
  }

  const fs::path truth = a / "work/log/truth";
  Json fig;
  fig["run_j1_wall_s"] = Seconds(start);
  const Json ate = EvalAte(a / "trajectory.tum", truth / "trajectory.tum", root / "ate");
  fig["ate_rmse_m"] = ate.at("translation_m").at("rmse");
  fig["ate_max_m"] = ate.at("translation_m").at("max");
  fig["ate_matched"] = ate.at("matched");

  // The alignment that ATE used (same library call), to bring the grid and markers over.
  const auto est_traj = strata::trajectory::ReadTum(a / "trajectory.tum");
  const auto align =
      strata::eval::ComputeAte(est_traj, strata::trajectory::ReadTum(truth / "trajectory.tum"), {});
  EXPECT_NEAR(align.translation_m.rmse, fig["ate_rmse_m"].get<double>(), 1e-9);
  const Rigid2 t2 = Planar(align.reference_from_estimate);

  const GridAgreement g = Agreement(strata::grid::ReadMap(truth / "grid.yaml"),
                                    strata::grid::ReadMap(a / "grid.yaml"), t2);
  fig["grid_agreement"] = g.agreement();
  fig["grid_coverage"] = g.coverage();
  fig["grid_cells_both_known"] = g.both_known;

  const Json loops = strata::ReadJsonFile(a / "work/loopclose/manifest.json").at("loops");
  fig["loops_accepted"] = loops.at("accepted");
  fig["loops_candidates"] = loops.at("candidates");
  EXPECT_EQ(strata::ReadJsonFile(a / "loops.json").at("accepted"), loops.at("accepted"));

  const auto truth_markers = strata::markers::ReadMarkers(truth / "markers.json");
  const auto est_markers = strata::markers::ReadMarkers(a / "markers.json");
  std::map<std::string, Eigen::Vector3d> found;
  for (const auto& m : est_markers.markers)
    found[m.name] = align.reference_from_estimate * m.position;
  int within = 0, spurious = 0;
  double worst = 0;
  Json per = Json::object();
  for (const auto& m : truth_markers.markers) {
    const auto it = found.find(m.name);
    if (it == found.end()) {
      per[m.name] = nullptr;
      continue;
    }
    const double err = (it->second - m.position).norm();
    per[m.name] = err;
    worst = std::max(worst, err);
    if (err <= Limit(th, "marker_error_m_max")) ++within;
  }
  for (const auto& m : est_markers.markers) {
    if (std::none_of(truth_markers.markers.begin(), truth_markers.markers.end(),
                     [&](const auto& t) { return t.name == m.name; }))
      ++spurious;
  }
  fig["markers_truth"] = truth_markers.markers.size();
  fig["markers_found"] = est_markers.markers.size();
  fig["markers_within_limit"] = within;
  fig["markers_spurious"] = spurious;
  fig["marker_error_m"] = per;
  fig["marker_error_m_worst"] = worst;

  CheckBundleManifest(a, {"grid", "grid_probability", "costmap", "markers", "trajectory", "graph",
                          "loop_audit", "scene", "preview"});

  const auto start_b = std::chrono::steady_clock::now();
  if (!reuse) {
    RunPipeline(b, vars, "log", 2);
    RunPipeline(b, vars + " PIPELINE=full", "bundle", 2);
    if (HasFatalFailure()) return;
  }
  fig["run_j2_wall_s"] = Seconds(start_b);
  auto ha = HashFiles(a), hb = HashFiles(b);
  for (const char* skip : {"resources.json", "report.html"}) {
    ha.erase(skip);
    hb.erase(skip);
  }
  EXPECT_EQ(ha, hb) << "-j1 and -j2 bundles differ";
  fig["determinism_files_compared"] = ha.size();
  fig["determinism_identical"] = ha == hb;
  WriteFigures("sim", fig);

  EXPECT_LE(fig["ate_rmse_m"].get<double>(), Limit(th, "ate_rmse_m_max"));
  EXPECT_GE(g.agreement(), Limit(th, "grid_agreement_min"));
  EXPECT_GE(g.coverage(), Limit(th, "grid_coverage_min"));
  EXPECT_GE(loops.at("accepted").get<double>(), Limit(th, "loops_accepted_min"));
  EXPECT_GE(within, Limit(th, "markers_within_limit_min"));
  EXPECT_LE(spurious, Limit(th, "markers_spurious_max"));
}

// The real MIT CSAIL CARMEN log, laser pipeline: completes with a bundle, a grid and accepted
// loop closures.
TEST(E2E, MitCsailLaserPipeline) {
  STRATA_DATA_OR_SKIP(clf, "carmen/mit-csail/mit-csail.clf");
  const Json th = Thresholds().at("mit_csail");
  const fs::path out = strata::testing::ScratchDir() / "out";
  const std::string vars = "DATA='" + clf.string() + "'";
  const auto start = std::chrono::steady_clock::now();
  RunPipeline(out, vars, "log", 1);
  RunPipeline(out, vars + " PIPELINE=laser", "bundle", 1);
  if (HasFatalFailure()) return;
  CheckBundleManifest(out, {"grid", "trajectory", "graph", "loop_audit", "scene"});
  const auto grid = strata::grid::ReadMap(out / "grid.yaml");
  size_t known = 0, occupied = 0;
  for (int8_t c : grid.cells) {
    known += c >= 0;
    occupied += c >= 50;
  }
  const Json loops = strata::ReadJsonFile(out / "work/loopclose/manifest.json").at("loops");
  Json fig;
  fig["run_wall_s"] = Seconds(start);
  fig["loops_accepted"] = loops.at("accepted");
  fig["loops_candidates"] = loops.at("candidates");
  fig["grid_known_m2"] = known * grid.resolution_m * grid.resolution_m;
  fig["grid_occupied_cells"] = occupied;
  fig["trajectory_poses"] = strata::trajectory::ReadTum(out / "trajectory.tum").size();
  WriteFigures("mit_csail", fig);
  EXPECT_GE(loops.at("accepted").get<double>(), Limit(th, "loops_accepted_min"));
  EXPECT_GE(fig["grid_known_m2"].get<double>(), Limit(th, "grid_known_m2_min"));
}

}  // namespace
