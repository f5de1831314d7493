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
  app.add_option("--objective", options.objective,
                 "chi2 (g2o maximum likelihood) or sesync (SE-Sync's isotropic chordal objective)")
      ->check(CLI::IsMember({"chi2", "sesync"}))
      ->capture_default_str();
  app.add_option("--robust", options.robust,
                 "Robust loss on loop closures: none, huber, cauchy, dcs")
      ->check(CLI::IsMember({"none", "huber", "cauchy", "dcs"}))
      ->capture_default_str();
  app.add_option(
         "--robust-scale", options.robust_scale,
         "Huber/Cauchy scale (sqrt chi2); DCS Phi (chi2); 0 = automatic (Phi = the chi2 gate "
         "16.27 in 2D, 22.46 in 3D)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--init", options.init,
                 "Initialisation: chordal (global), tree (odometry chain), random (uniform "
                 "rotations, fixed seed), twisted (odometry chain wound one turn about z: a poor "
                 "start, for testing the certificate), none")
      ->check(CLI::IsMember({"chordal", "tree", "random", "twisted", "none"}))
      ->capture_default_str();
  app.add_option("--max-iterations", options.max_iterations,
                 "Levenberg-Marquardt iteration cap per round")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  app.add_option("--function-tolerance", options.function_tolerance,
                 "Relative cost decrease that ends the solve")
      ->check(CLI::Range(1e-16, 1e-1))
      ->capture_default_str();
  app.add_flag("!--no-certify", options.certify,
               "Skip SE-Sync's certificate of global optimality (certificate.json)");
  app.add_option("--escape", options.escape,
                 "When the certificate fails: none, chordal (restart from the chordal estimate), "
                 "staircase (Riemannian staircase), auto (chordal, then staircase)")
      ->check(CLI::IsMember({"none", "chordal", "staircase", "auto"}))
      ->capture_default_str();
  app.add_option("--certificate-eta", options.certificate_eta,
                 "Certified when the smallest eigenvalue of the certificate matrix is >= -eta")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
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
