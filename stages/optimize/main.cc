#include "stages/optimize/optimize.h"

#include "common/cli.h"

int main(int argc, char** argv) {
  strata::cli::Tool tool(
      "strata-optimize",
      "Optimises a pose graph (strata.posegraph folder, g2o or TORO file) with Ceres.");
  strata::optimize::Options options;
  CLI::App& app = tool.app();
  app.add_option("graph", options.graph,
                 "Pose graph: strata.posegraph folder, .pgr, .g2o, .graph/.toro")
      ->required();
  tool.AddOutOption(&options.out);
  strata::optimize::OptionTable().AddFlags(app, &options);
  tool.AddThreadsOption(&options.threads);
  return tool.Run(argc, argv, [&] {
    strata::Progress progress("strata-optimize", "iterations",
                              static_cast<size_t>(options.max_iterations));
    const strata::optimize::Result result = strata::optimize::Run(options, progress);
    progress.Finish();
    std::fprintf(stderr,
                 "strata-optimize: %zu nodes, %zu edges; %s %.6g -> %.6g; chi2 %.6g, F %.6g; %d "
                 "iterations%s\n",
                 result.graph.nodes.size(), result.graph.edges.size(), options.objective.c_str(),
                 result.report.initial_objective, result.report.final_objective, result.report.chi2,
                 result.report.sesync, result.report.iterations,
                 result.report.outliers > 0
                     ? (", " + std::to_string(result.report.outliers) + " outliers").c_str()
                     : "");
    const strata::posegraph_solver::SeSyncReport& s = result.report.sesync_report;
    if (s.certificate_computed) {
      const std::string verdict =
          strata::optimize::CertificateVerdict(result.report, options.objective == "chi2");
      std::fprintf(stderr, "strata-optimize: %s%s (solve %.3f s, certificate %.3f s)\n",
                   s.certificate.certified ? "" : "warning: ", verdict.c_str(),
                   result.report.solve_seconds, result.report.certificate_seconds);
    }
  });
}
