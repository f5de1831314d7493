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
  app.add_option("--keyframe-distance", l.keyframe_distance_m, "New keyframe after this travel, m");
  app.add_option("--keyframe-rotation", l.keyframe_rotation_rad,
                 "New keyframe after this rotation, rad");
  app.add_option("--submap-keyframes", l.submap_keyframes,
                 "Keyframes in the local submap matched against");
  app.add_option("--max-range", l.max_range_m, "Beams beyond are not matched, m");
  app.add_option("--resolution", l.resolution_m, "Likelihood field cell size, m");
  app.add_option("--sigma", l.sigma_m, "Likelihood field kernel width, m");
  app.add_option("--voxel", l.voxel_m, "Thinning of the matched scan, m");
  app.add_option("--window-linear", l.window_linear_m, "Correlative search half-width, m");
  app.add_option("--window-angular", l.window_angular_rad, "Correlative search half-width, rad");
  app.add_option("--no-odometry-window-linear", l.no_odometry_window_linear_m,
                 "Search half-width without odometry (constant-velocity seed), m");
  app.add_option("--no-odometry-window-angular", l.no_odometry_window_angular_rad,
                 "Search half-width without odometry (constant-velocity seed), rad");
  app.add_option("--angular-step", l.angular_step_rad, "Correlative search step, rad");
  app.add_option("--min-score", l.min_score, "Matches scoring below use odometry");
  app.add_option("--degenerate-ratio", l.degenerate_ratio,
                 "Hessian eigenvalue ratio below which a match is degenerate");
  app.add_option("--information-scale", l.information_scale,
                 "Fit curvature to information factor (accounts for correlated beams)");
  app.add_option("--odom-trans-per-m", l.odometry.trans_per_m, "Odometry sigma per metre");
  app.add_option("--odom-rot-per-rad", l.odometry.rot_per_rad, "Odometry yaw sigma per radian");
  app.add_option("--odom-rot-per-m", l.odometry.rot_per_m, "Odometry yaw sigma per metre, rad/m");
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
                 "fit and field of each match. Outputs are identical for any value");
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
