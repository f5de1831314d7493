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
  strata::sim::OptionTable().AddFlags(app, &options);
  tool.AddThreadsOption(&options.threads);
  tool.AddOutOption(&options.out);
  return tool.Run(argc, argv, [&] { strata::sim::Run(options, tool.name()); });
}
