// strata-sim WORLD.json --seed N --out DIR: a simulated wheelchair log with ground truth.
#include "common/cli.h"
#include "stages/sim/sim.h"

int main(int argc, char** argv) {
  strata::cli::Tool tool("strata-sim",
                         "Simulates a wheelchair log (2D laser, wheel odometry, Kinect RGB-D) with "
                         "ground truth from a world description, or exports its object database.");
  strata::sim::Options options;
  CLI::App& app = tool.app();
  app.add_option("world", options.world, "World description (strata.world v1 JSON)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--route", options.route,
                 "Drive this route (strata.sim_route v1 JSON) instead of the world's own")
      ->check(CLI::ExistingFile);
  app.add_option("--moves", options.moves,
                 "Move furniture and objects (strata.sim_moves v1 JSON): the world rearranged, "
                 "as a later session sees it")
      ->check(CLI::ExistingFile);
  app.add_option("--seed", options.seed, "Noise seed (textures and motion do not depend on it)");
  app.add_option("--max-duration", options.max_duration_s,
                 "Cut the route after this many seconds (0 = the world's max_duration_s)");
  app.add_option(
      "--camera-rate", options.camera_rate_hz,
      "RGB-D keyframe rate in Hz, up to the Kinect's 30 (0 = the world's, 5 by default)");
  app.add_flag("--no-rgbd", options.no_rgbd, "Laser and odometry only");
  app.add_option("--grid-resolution", options.grid_resolution_m,
                 "Resolution of the true occupancy grids, metres")
      ->check(CLI::Range(0.01, 1.0));
  app.add_flag("--export-objects", options.export_objects,
               "Write the world's object database to --out instead of a log");
  tool.AddThreadsOption(&options.threads);
  tool.AddOutOption(&options.out);
  return tool.Run(argc, argv, [&] { strata::sim::Run(options, tool.name()); });
}
