// strata-rasterize GRAPH LOG [LOG...] --out DIR: occupancy grid, probability layer, costmap,
// trajectory.
#include "common/cli.h"
#include "stages/rasterize/rasterize.h"

int main(int argc, char** argv) {
  strata::cli::Tool tool("strata-rasterize",
                         "Ray casts every scan of a log from the optimised poses into a log-odds "
                         "occupancy grid; writes grid.pgm/yaml, grid.exr, costmap.pgm/yaml and "
                         "trajectory.tum.");
  strata::rasterize::Options o;
  CLI::App& app = tool.app();
  app.add_option("graph", o.graph, "Pose graph folder (or a .tum trajectory with every scan)")
      ->required();
  std::vector<std::filesystem::path> logs;
  app.add_option("log", logs,
                 "Log folder the graph was built from; several: the sessions of a joint graph "
                 "(node id >> 32 = the log's index)")
      ->required();
  tool.AddOutOption(&o.out);
  strata::rasterize::OptionTable().AddFlags(app, &o);
  return tool.Run(argc, argv, [&] {
    o.log = logs.at(0);
    o.session_logs.assign(logs.begin() + 1, logs.end());
    strata::rasterize::Run(o, tool.name());
  });
}
