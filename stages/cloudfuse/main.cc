#include <iostream>
#include <tuple>

#include "common/cli.h"
#include "stages/cloudfuse/cloudfuse.h"

int main(int argc, char** argv) {
  strata::cli::Tool tool("strata-cloudfuse",
                         "3D map: node clouds moved by the optimised poses, fused into a voxel "
                         "map and an OctoMap, outliers removed, ground/obstacle labels.");
  strata::cloudfuse::Options o;
  auto& app = tool.app();
  std::vector<std::filesystem::path> inputs;
  app.add_option("inputs", inputs,
                 "POSES EXTRACT: an optimised pose graph folder (SE(3)) or a TUM trajectory of "
                 "the base (*.tum) the keyframes are placed on by their stamps, and the extract "
                 "folder with the node clouds; more pairs (trajectories only): further sessions "
                 "in the same map frame")
      ->required();
  tool.AddOutOption(&o.out);
  strata::cloudfuse::OptionTable().AddFlags(app, &o);
  strata::cloudfuse::TrajectoryOptionTable().AddFlags(app, &o);
  tool.AddThreadsOption(&o.threads);
  return tool.Run(argc, argv, [&] {
    auto pairs = strata::cli::PathPairs(inputs, "POSES EXTRACT");
    std::tie(o.graph, o.features) = pairs.front();
    o.sessions.assign(pairs.begin() + 1, pairs.end());
    const auto s = strata::cloudfuse::Run(o);
    std::cerr << "strata-cloudfuse: " << s.nodes << " nodes, " << s.input_points << " points -> "
              << s.points << " (" << s.ground << " ground, " << s.obstacle << " obstacle)";
    if (s.unplaced > 0) std::cerr << "; " << s.unplaced << " keyframes without a pose left out";
    std::cerr << "\n";
  });
}
