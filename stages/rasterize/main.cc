// strata-rasterize GRAPH LOG --out DIR: occupancy grid, probability layer, costmap, trajectory.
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
  app.add_option("log", o.log, "Log folder the graph was built from")->required();
  tool.AddOutOption(&o.out);
  app.add_option("--resolution", o.resolution_m, "Cell size, m");
  app.add_option("--max-range", o.max_range_m, "Returns beyond are no return, m");
  app.add_option("--no-return-free", o.no_return_free_m,
                 "Free space marked along beams without return, m (0: none)");
  app.add_option("--log-odds-hit", o.log_odds_hit, "Log-odds added at a return");
  app.add_option("--log-odds-miss", o.log_odds_miss, "Log-odds added along a beam (negative)");
  app.add_option("--log-odds-clamp", o.log_odds_clamp, "Log-odds limit");
  app.add_option("--margin", o.margin_m, "Unknown border around the map, m");
  app.add_option("--robot-radius", o.robot_radius_m, "Wheelchair footprint radius, m");
  app.add_option("--inflation-radius", o.inflation_radius_m, "Costmap inflation radius, m");
  app.add_option("--cost-scaling", o.cost_scaling_factor, "Inflation cost decay, 1/m");
  return tool.Run(argc, argv, [&] { strata::rasterize::Run(o, tool.name()); });
}
