#include <cstdio>
#include <optional>

#include "common/cli.h"
#include "common/error.h"
#include "formats/log/log.h"
#include "stages/eval/corrected.h"
#include "stages/eval/eval.h"

namespace fs = std::filesystem;
using strata::Json;

int main(int argc, char** argv) {
  strata::cli::Tool tool(
      "strata-eval",
      "Scores trajectories and pose graphs (JSON on stdout, --out DIR/metrics.json).");
  CLI::App& app = tool.app();
  app.require_subcommand(1);
  fs::path out;
  fs::path a, b;
  strata::eval::AteOptions ate;
  strata::eval::RpeOptions rpe;
  strata::eval::RelationsOptions rel;
  fs::path solution;

  CLI::App* ate_cmd = app.add_subcommand(
      "ate", "Absolute trajectory error after SE(3) (or Sim(3)) Umeyama alignment");
  ate_cmd->add_option("estimate", a, "Estimated trajectory (TUM)")->required();
  ate_cmd->add_option("reference", b, "Reference trajectory (TUM)")->required();
  strata::eval::AteOptionTable().AddFlags(*ate_cmd, &ate);
  ate_cmd->add_option("--out", out, "Also write DIR/metrics.json and DIR/manifest.json");

  CLI::App* rpe_cmd =
      app.add_subcommand("rpe", "Relative pose error over pose pairs --delta seconds apart");
  rpe_cmd->add_option("estimate", a, "Estimated trajectory (TUM)")->required();
  rpe_cmd->add_option("reference", b, "Reference trajectory (TUM)")->required();
  strata::eval::RpeOptionTable().AddFlags(*rpe_cmd, &rpe);
  rpe_cmd->add_option("--out", out, "Also write DIR/metrics.json and DIR/manifest.json");

  CLI::App* rel_cmd = app.add_subcommand("relations", "Kuemmerle et al. 2009 relations metric");
  rel_cmd->add_option("trajectory", a, "Trajectory with stamps (TUM)")->required();
  rel_cmd->add_option("relations", b, "Relations file (t1 t2 x y z roll pitch yaw)")->required();
  strata::eval::RelationsOptionTable().AddFlags(*rel_cmd, &rel);
  rel_cmd->add_option("--out", out, "Also write DIR/metrics.json and DIR/manifest.json");

  CLI::App* graph_cmd =
      app.add_subcommand("graph", "g2o chi2 and SE-Sync objective F of a pose graph");
  graph_cmd->add_option("graph", a, "Pose graph (strata.posegraph folder, .pgr, .g2o, .graph)")
      ->required();
  graph_cmd->add_option("--solution", solution, "Poses to score the graph's edges at (same ids)");
  graph_cmd->add_option("--out", out, "Also write DIR/metrics.json and DIR/manifest.json");

  CLI::App* grid_cmd =
      app.add_subcommand("grid", "Occupancy agreement of two nav2 maps (cells known in both)");
  grid_cmd->add_option("a", a, "Map YAML (nav2)")->required();
  grid_cmd->add_option("b", b, "Reference map YAML (nav2)")->required();
  strata::eval::GridOptions grid;
  strata::eval::GridOptionTable().AddFlags(*grid_cmd, &grid);
  grid_cmd->add_option("--out", out, "Also write DIR/metrics.json and DIR/manifest.json");

  CLI::App* markers_cmd = app.add_subcommand("markers", "Marker position errors, matched by name");
  markers_cmd->add_option("estimate", a, "Estimated markers (strata.markers JSON)")->required();
  markers_cmd->add_option("reference", b, "Reference markers (strata.markers JSON)")->required();
  markers_cmd->add_option("--out", out, "Also write DIR/metrics.json and DIR/manifest.json");

  CLI::App* corrected_cmd = app.add_subcommand(
      "corrected",
      "ATE of a raw log's trajectory against a corrected CARMEN log of the same recording, its "
      "scans matched by identical ranges (and the grid agreement with --grid)");
  fs::path raw_log, corrected_log, grid_a, grid_b;
  corrected_cmd->add_option("trajectory", a, "Trajectory of the raw log (TUM)")->required();
  corrected_cmd->add_option("raw_log", raw_log, "The raw log (strata log folder)")->required();
  corrected_cmd
      ->add_option("corrected_log", corrected_log,
                   "The corrected log (strata log folder imported from the corrected CARMEN file, "
                   "with its groundtruth.tum)")
      ->required();
  corrected_cmd->add_option("--grid", grid_a, "Our map YAML (nav2), in the trajectory's frame");
  corrected_cmd->add_option("--reference-grid", grid_b,
                            "Map YAML rasterised from the corrected log's poses");
  fs::path reference_out;
  corrected_cmd->add_option("--reference-out", reference_out,
                            "Write the corrected poses at the raw log's stamps (TUM): a ground "
                            "truth for the raw log at those scans");
  corrected_cmd->add_option("--out", out, "Also write DIR/metrics.json and DIR/manifest.json");
  CLI::App* crisp_cmd = app.add_subcommand(
      "crispness",
      "Median distance, in cells, from every scan end point on the optimised poses to the nearest "
      "occupied cell of the grid");
  fs::path log_dir;
  strata::eval::CrispnessOptions crisp;
  crisp_cmd->add_option("grid", a, "Map YAML (nav2), e.g. rasterize's grid.yaml")->required();
  crisp_cmd->add_option("trajectory", b, "One pose per scan (TUM), e.g. rasterize's trajectory.tum")
      ->required();
  crisp_cmd->add_option("log", log_dir, "The strata log the map was made from")->required();
  strata::eval::CrispnessOptionTable().AddFlags(*crisp_cmd, &crisp);
  crisp_cmd->add_option("--out", out, "Also write DIR/metrics.json and DIR/manifest.json");

  return tool.Run(argc, argv, [&] {
    Json metrics;
    Json options = Json::object();
    std::vector<fs::path> inputs{a};
    if (ate_cmd->parsed()) {
      metrics = strata::eval::ToJson(strata::eval::ComputeAte(strata::trajectory::ReadTum(a),
                                                              strata::trajectory::ReadTum(b), ate));
      options = strata::eval::AteOptionTable().ToJson(ate);
      inputs.push_back(b);
    } else if (rpe_cmd->parsed()) {
      metrics = strata::eval::ToJson(strata::eval::ComputeRpe(strata::trajectory::ReadTum(a),
                                                              strata::trajectory::ReadTum(b), rpe));
      options = strata::eval::RpeOptionTable().ToJson(rpe);
      inputs.push_back(b);
    } else if (rel_cmd->parsed()) {
      metrics = strata::eval::ToJson(strata::eval::ScoreRelations(
          strata::trajectory::ReadTum(a), strata::eval::ReadRelations(b), rel));
      options = strata::eval::RelationsOptionTable().ToJson(rel);
      inputs.push_back(b);
    } else if (grid_cmd->parsed()) {
      metrics = strata::eval::ToJson(strata::eval::CompareGrids(
          strata::grid::ReadMap(a), strata::grid::ReadMap(b), grid.tolerance_cells));
      options = strata::eval::GridOptionTable().ToJson(grid);
      inputs.push_back(b);
    } else if (corrected_cmd->parsed()) {
      if (grid_a.empty() != grid_b.empty()) {
        throw strata::UsageError("--grid and --reference-grid go together");
      }
      std::optional<strata::grid::OccupancyGrid> ga, gb;
      if (!grid_a.empty()) {
        ga = strata::grid::ReadMap(grid_a);
        gb = strata::grid::ReadMap(grid_b);
      }
      const strata::log::LogReader raw(raw_log), corrected(corrected_log);
      const strata::eval::CorrectedScore score = strata::eval::ScoreAgainstCorrected(
          strata::trajectory::ReadTum(a), raw, corrected, ga ? &*ga : nullptr, gb ? &*gb : nullptr);
      if (!reference_out.empty()) strata::trajectory::WriteTum(reference_out, score.reference);
      metrics = strata::eval::ToJson(score);
      inputs.push_back(raw.manifest_path());
      inputs.push_back(corrected.manifest_path());
      if (!grid_a.empty()) {
        inputs.push_back(grid_a);
        inputs.push_back(grid_b);
      }
    } else if (crisp_cmd->parsed()) {
      const strata::log::LogReader reader(log_dir);
      if (!reader.info().laser) {
        throw strata::Error(reader.manifest_path().string() + ": the log has no laser scans");
      }
      metrics = strata::eval::ToJson(
          strata::eval::ComputeCrispness(strata::grid::ReadMap(a), strata::trajectory::ReadTum(b),
                                         reader.ReadScans(), *reader.info().laser, crisp));
      options = strata::eval::CrispnessOptionTable().ToJson(crisp);
      inputs.push_back(b);
      inputs.push_back(reader.manifest_path());
    } else if (markers_cmd->parsed()) {
      metrics = strata::eval::ToJson(strata::eval::CompareMarkers(strata::markers::ReadMarkers(a),
                                                                  strata::markers::ReadMarkers(b)));
      inputs.push_back(b);
    } else {
      const strata::posegraph::Graph graph = strata::posegraph::ReadAnyGraph(a);
      std::optional<strata::posegraph::Graph> sol;
      if (!solution.empty()) {
        sol = strata::posegraph::ReadAnyGraph(solution);
        inputs.push_back(solution);
      }
      metrics =
          strata::eval::ToJson(strata::eval::ScoreGraph(graph, sol ? &*sol : nullptr, solution));
    }
    if (!out.empty()) strata::eval::WriteMetrics(out, metrics, inputs, options);
    std::printf("%s\n", metrics.dump(2).c_str());
  });
}
