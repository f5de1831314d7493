#include "stages/optimize/optimize.h"

#include <algorithm>

#include "common/cli.h"
#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "common/version.h"
#include "core/posegraph_solver/costs.h"
#include "formats/trajectory/tum.h"

namespace strata::optimize {
namespace fs = std::filesystem;

namespace {

trajectory::Trajectory NodeTrajectory(const posegraph::Graph& graph) {
  trajectory::Trajectory t;
  t.reserve(graph.nodes.size());
  for (const posegraph::Node& n : graph.nodes) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    if (graph.is_se2()) {
      pose.linear() = Eigen::AngleAxisd(n.pose2.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      pose.translation() = Eigen::Vector3d(n.pose2.x, n.pose2.y, 0.0);
    } else {
      pose = n.pose3;
    }
    t.push_back({*n.stamp, pose});
  }
  std::stable_sort(t.begin(), t.end(),
                   [](const auto& a, const auto& b) { return a.stamp < b.stamp; });
  return t;
}

Json OptionsJson(const Options& o, int threads) {
  // `threads` is left out: outputs do not depend on it, and the manifest must not either.
  return {{"objective", o.objective},           {"robust", o.robust},
          {"robust_scale", o.robust_scale},     {"init", o.init},
          {"max_iterations", o.max_iterations}, {"function_tolerance", o.function_tolerance}};
}

}  // namespace

Result Run(const Options& options, Progress& progress) {
  posegraph_solver::SolveOptions solve;
  solve.objective = posegraph_solver::ParseObjective(options.objective);
  solve.robust = posegraph_solver::ParseRobust(options.robust);
  solve.initialization = posegraph_solver::ParseInitialization(options.init);
  if (!(options.robust_scale >= 0.0)) throw UsageError("--robust-scale must not be negative");
  if (options.max_iterations < 1) throw UsageError("--max-iterations must be at least 1");
  solve.robust_scale = options.robust_scale;
  solve.max_iterations = options.max_iterations;
  solve.function_tolerance = options.function_tolerance;
  solve.threads = options.threads == 0 ? cli::DefaultThreads() : options.threads;

  Result result;
  result.graph = posegraph::ReadAnyGraph(options.graph);
  result.input_chi2 = posegraph_solver::Chi2(result.graph);
  result.input_sesync = posegraph_solver::SeSyncObjective(result.graph);
  result.report = posegraph_solver::Solve(result.graph, solve, progress);

  EnsureWritableDirectory(options.out);
  // An old manifest would vouch for files this run is about to replace.
  fs::remove(options.out / "manifest.json");
  Manifest manifest;
  manifest.tool = "strata-optimize";
  manifest.tool_version = ::strata::kVersion;
  manifest.AddInput(
      options.out,
      fs::is_directory(options.graph) ? options.graph / "manifest.json" : options.graph, "graph");
  manifest.options = OptionsJson(options, solve.threads);
  posegraph::WriteG2oFile(options.out / "graph.g2o", result.graph);
  manifest.AddFile(options.out, "g2o", "graph.g2o");
  const bool stamped = !result.graph.nodes.empty() &&
                       std::all_of(result.graph.nodes.begin(), result.graph.nodes.end(),
                                   [](const posegraph::Node& n) { return n.stamp.has_value(); });
  if (stamped) {
    trajectory::WriteTum(options.out / "trajectory.tum", NodeTrajectory(result.graph));
    manifest.AddFile(options.out, "trajectory", "trajectory.tum");
  }
  const posegraph_solver::SolveReport& r = result.report;
  const Json report = {{"format", kReportFormat},
                       {"version", kReportVersion},
                       {"objective", options.objective},
                       {"robust", options.robust},
                       {"nodes", result.graph.nodes.size()},
                       {"edges", result.graph.edges.size()},
                       {"input_chi2", result.input_chi2},
                       {"input_sesync", result.input_sesync},
                       {"initial_objective", r.initial_objective},
                       {"final_objective", r.final_objective},
                       {"chi2", r.chi2},
                       {"sesync", r.sesync},
                       {"iterations", r.iterations},
                       {"outliers", r.outliers},
                       {"converged", r.converged}};
  WriteJsonFile(options.out / "solve.json", report);
  manifest.AddFile(options.out, "report", "solve.json");
  manifest.extra["chi2"] = r.chi2;
  manifest.extra["sesync"] = r.sesync;
  posegraph::WriteGraphFolder(options.out, result.graph, manifest);
  return result;
}

}  // namespace strata::optimize
