#include "stages/optimize/optimize.h"

#include <algorithm>
#include <cstdio>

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

}  // namespace

const cli::OptionTable<Options>& OptionTable() {
  using T = cli::OptionTable<Options>;
  static const T table = {
      {"objective", "--objective", &Options::objective,
       "chi2 (g2o maximum likelihood) or sesync (SE-Sync's isotropic chordal objective)",
       cli::kValue, CLI::IsMember({"chi2", "sesync"})},
      {"robust", "--robust", &Options::robust,
       "Robust loss on loop closures: none, huber, cauchy, dcs", cli::kValue,
       CLI::IsMember({"none", "huber", "cauchy", "dcs"})},
      {"robust_scale", "--robust-scale", &Options::robust_scale,
       "Huber/Cauchy scale (sqrt chi2); DCS Phi (chi2); 0 = automatic (Phi = the chi2 gate "
       "16.27 in 2D, 22.46 in 3D)",
       cli::kValue, CLI::NonNegativeNumber},
      {"init", "--init", &Options::init,
       "Initialisation: chordal (global), tree (odometry chain), random (uniform rotations, "
       "fixed seed), twisted (odometry chain wound one turn about z: a poor start, for testing "
       "the certificate), none",
       cli::kValue, CLI::IsMember({"chordal", "tree", "random", "twisted", "none"})},
      {"max_iterations", "--max-iterations", &Options::max_iterations,
       "Levenberg-Marquardt iteration cap per round", cli::kValue, CLI::Range(1, 100000)},
      {"function_tolerance", "--function-tolerance", &Options::function_tolerance,
       "Relative cost decrease that ends the solve", cli::kValue, CLI::Range(1e-16, 1e-1)},
      {"certify", "--certify", &Options::certify,
       "SE-Sync's certificate of global optimality (certificate.json); --no-certify skips it",
       cli::kOnOff},
      {"escape", "--escape", &Options::escape,
       "When the certificate fails: none, chordal (restart from the chordal estimate), staircase "
       "(Riemannian staircase), auto (chordal, then staircase)",
       cli::kValue, CLI::IsMember({"none", "chordal", "staircase", "auto"})},
      {"certificate_eta", "--certificate-eta", &Options::certificate_eta,
       "Certified when the smallest eigenvalue of the certificate matrix is >= -eta", cli::kValue,
       CLI::PositiveNumber}};
  return table;
}

namespace {

// Whether SE-Sync's relaxation is exact on the problem: yes when the rank-d point is certified,
// no when the staircase certified a higher-rank optimum below it, unknown (null) otherwise.
Json RelaxationExact(const posegraph_solver::SeSyncReport& s) {
  if (s.certificate.certified) return true;
  if (s.relaxation_certified) return false;
  return nullptr;
}

// certificate.json: what was certified, the verdict and its bounds (certificate.h).
Json CertificateJson(const Options& o, const Result& result) {
  const posegraph_solver::SeSyncReport& s = result.report.sesync_report;
  const posegraph_solver::Certificate& c = s.certificate;
  const size_t edges = result.graph.edges.size();
  const size_t kept = edges - static_cast<size_t>(result.report.outliers);
  std::string problem = "SE-Sync's F over the graph's " + std::to_string(kept) + " edges";
  if (o.robust != "none") {
    problem = "the final reweighted least-squares problem of --robust " + o.robust +
              ": F over the " + std::to_string(kept) + " edges kept (weight 1), the " +
              std::to_string(result.report.outliers) +
              " set aside weight 0; certified for these weights only";
  }
  const std::string solution =
      o.objective == "sesync"
          ? "the poses written (graph.g2o)"
          : "the F optimum that the chi2 solve started from (the start is kept when its chi2 "
            "is lower); chi2 (anisotropic, quaternion errors) itself has no such certificate";
  return {{"format", kCertificateFormat},
          {"version", kCertificateVersion},
          {"certified", c.certified},
          {"lambda_min", c.lambda_min},
          {"lambda_converged", c.lambda_converged},
          {"eta", c.eta},
          {"objective_F", c.objective},
          {"lower_bound", c.lower_bound},
          {"duality_gap", c.duality_gap},
          {"relative_suboptimality_bound", c.relative_suboptimality_bound},
          {"rank", c.rank},
          {"problem", problem},
          {"robust", o.robust},
          {"edges_certified", kept},
          {"edges_set_aside", result.report.outliers},
          {"certified_solution", solution},
          {"output_F", result.report.sesync},
          {"first_lambda_min", s.first.lambda_min},
          {"first_certified", s.first.certified},
          {"escape_allowed", o.escape},
          {"escape", s.escape},
          {"staircase_rank", s.staircase_rank},
          {"limit_reached", s.limit_reached},
          {"relaxation_exact", RelaxationExact(s)},
          {"relaxation_certified", s.relaxation_certified},
          {"relaxation_rank", s.relaxation_rank},
          {"relaxation_objective_F", s.relaxation_objective},
          {"relaxation_lower_bound", s.relaxation_lower_bound},
          {"tolerance_tightenings", s.tightenings},
          {"time", "resources.json certificate_s (outside the deterministic files)"}};
}

}  // namespace

std::string CertificateWarning(const posegraph_solver::SolveReport& r) {
  const posegraph_solver::SeSyncReport& s = r.sesync_report;
  const posegraph_solver::Certificate& c = s.certificate;
  char text[512];
  if (s.relaxation_certified) {
    std::snprintf(text, sizeof text,
                  "not certified globally optimal: SE-Sync's relaxation is not exact on this graph "
                  "(its certified optimum has rank %d and F %.6g, below F %.6g of the best rank-%d "
                  "solution found, whose lambda_min is %.3g); that solution is within a relative "
                  "%.3g of the global optimum of F",
                  s.relaxation_rank, s.relaxation_objective, c.objective,
                  r.sesync_report.certificate.rank, c.lambda_min, c.relative_suboptimality_bound);
    return text;
  }
  std::snprintf(text, sizeof text,
                "not certified globally optimal: lambda_min %.3g < -eta %.3g (a local minimum "
                "or saddle of F %.6g; escape: %s%s)",
                c.lambda_min, c.eta, c.objective, r.sesync_report.escape.c_str(),
                r.sesync_report.limit_reached ? ", limit reached" : "");
  return text;
}

std::string CertificateVerdict(const posegraph_solver::SolveReport& r, bool chi2) {
  const posegraph_solver::Certificate& c = r.sesync_report.certificate;
  if (!c.certified) return CertificateWarning(r);
  char text[320];
  std::snprintf(text, sizeof text,
                "certified globally optimal%s: lambda_min %.3g >= -eta %.3g, F %.6g, duality gap "
                "%.3g, relative suboptimality bound %.3g%s%s",
                chi2 ? " (the SE-Sync F optimum chi2 was refined from)" : "", c.lambda_min, c.eta,
                c.objective, c.duality_gap, c.relative_suboptimality_bound,
                r.sesync_report.escape == "none" ? "" : ", after escape: ",
                r.sesync_report.escape == "none" ? "" : r.sesync_report.escape.c_str());
  return text;
}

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
  solve.certify = options.certify;
  solve.escape = posegraph_solver::ParseEscape(options.escape);
  if (!(options.certificate_eta > 0.0)) throw UsageError("--certificate-eta must be positive");
  solve.certificate_eta = options.certificate_eta;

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
  manifest.options = OptionTable().ToJson(options);
  // graph.g2o holds the problem the last solve solved: a robust solve's set-aside loops are left
  // out, so that g2o or evo users re-solving the file are not pulled by them (graph.pgr keeps
  // every edge).
  posegraph::Graph exported = result.graph;
  exported.edges.clear();
  for (size_t k = 0; k < result.graph.edges.size(); ++k) {
    if (result.report.kept.empty() || result.report.kept[k]) {
      exported.edges.push_back(result.graph.edges[k]);
    }
  }
  posegraph::WriteG2oFile(options.out / "graph.g2o", exported);
  manifest.AddFile(options.out, "g2o", "graph.g2o");
  manifest.extra["g2o_edges"] = exported.edges.size();
  manifest.extra["g2o_chi2"] = posegraph_solver::Chi2(exported);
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
  if (r.sesync_report.certificate_computed) {
    const Json certificate = CertificateJson(options, result);
    WriteJsonFile(options.out / "certificate.json", certificate);
    manifest.AddFile(options.out, "certificate", "certificate.json");
    const posegraph_solver::Certificate& c = r.sesync_report.certificate;
    manifest.extra["certified"] = c.certified;
    if (!c.certified) manifest.extra["warnings"] = Json::array({CertificateWarning(r)});
    // The bundle gathers every stage's metrics into its manifest and report.html.
    manifest.extra["metrics"] = {
        {"pose_graph_certified", c.certified},
        {"pose_graph_lambda_min", c.lambda_min},
        {"pose_graph_relative_suboptimality_bound", c.relative_suboptimality_bound},
        {"pose_graph_certificate", CertificateVerdict(r, options.objective == "chi2")}};
    cli::RecordResourceFigure("certificate_s", r.certificate_seconds);
    cli::RecordResourceFigure("solve_s", r.solve_seconds);
  }
  posegraph::WriteGraphFolder(options.out, result.graph, manifest);
  return result;
}

}  // namespace strata::optimize
