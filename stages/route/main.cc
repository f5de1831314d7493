// strata-route BUNDLE --to NAME|X,Y [--from NAME|X,Y,YAW] [--voice WAV [--confirm]] --out DIR
#include "common/cli.h"
#include "stages/route/route.h"

int main(int argc, char** argv) {
  strata::cli::Tool tool(
      "strata-route",
      "Plans a path on a map bundle to a destination named by text, by voice or "
      "by coordinates (costmap from grid and cloud, Dijkstra or A*, smoothing).");
  strata::route::Options o;
  CLI::App& app = tool.app();
  app.add_option("bundle", o.bundle,
                 "Map bundle folder (grid.yaml, markers.json, trajectory.tum, "
                 "cloud.pcd)")
      ->required();
  tool.AddOutOption(&o.out);
  strata::route::OptionTable().AddFlags(app, &o);
  return tool.Run(argc, argv, [&] {
    strata::Progress progress = strata::Progress::Silent();
    strata::route::Run(o, progress);
  });
}
