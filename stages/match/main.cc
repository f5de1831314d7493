// strata-match LOG_DIR --out DIR: the front end (keyframes, scan matching, pose graph).
#include "common/cli.h"
#include "common/manifest.h"
#include "formats/features/features.h"
#include "stages/match/match.h"
#include "stages/match/visual/visual_match.h"

int main(int argc, char** argv) {
  strata::cli::Tool tool("strata-match",
                         "Front end: keyframes and scan matching seeded by odometry; writes a pose "
                         "graph with odometry and scan edges.");
  strata::match::Options options;
  strata::match::LaserOptions& l = options.laser;
  CLI::App& app = tool.app();
  app.add_option("log", options.log, "Log folder (strata.log)")->required();
  tool.AddOutOption(&options.out);
  app.add_option(
      "--sensor", options.sensor,
      "laser|visual|auto: the front end to run (auto: visual when LOG is a strata-extract "
      "folder, else laser when the log has scans)");
  strata::match::LaserOptionTable().AddFlags(app, &l);
  strata::match::visual::Options v;
  app.add_flag("--icp,!--no-icp", v.icp, "visual: refine pairs by GICP on the node clouds");
  app.add_option("--icp-voxel", v.icp_options.voxel_m, "visual: GICP's voxel subsampling, m");
  app.add_option("--icp-max-gap", v.icp_max_gap,
                 "visual: GICP for pairs at most this many keyframes apart");
  app.add_option("--icp-max-iterations", v.icp_options.max_iterations,
                 "visual: GICP Gauss-Newton steps at most");
  app.add_option("--icp-epsilon", v.icp_options.epsilon_translation_m,
                 "visual: GICP converged when a step moves the translation less, m");
  app.add_option("--icp-min-cost-decrease", v.icp_options.min_cost_decrease,
                 "visual: GICP converged when a step lowers the mean cost by less (share)");
  app.add_option("--threads", v.threads,
                 "Worker threads (0 = all cores): visual pairs in parallel; laser: the search, "
                 "fit and field of each match. Outputs are identical for any value")
      ->envname(strata::cli::kThreadsVariable);
  return tool.Run(argc, argv, [&] {
    const bool keyframes =
        strata::ManifestFormatOf(options.log) == strata::features::kManifestFormat;
    if (options.sensor == "visual" || (options.sensor == "auto" && keyframes)) {
      // RGB-D front end: LOG is a strata-extract folder
      v.features = options.log;
      v.out = options.out;
      strata::match::visual::Run(v);
      return;
    }
    l.threads = v.threads;
    strata::match::Run(options, tool.name());
  });
}
