#include <iostream>

#include "common/cli.h"
#include "stages/merge/visual_merge.h"

int main(int argc, char** argv) {
  strata::cli::Tool tool("strata-merge",
                         "Visual and laser constraints in one graph: RGB-D keyframe pairs "
                         "matched, moved to the base frame, projected to SE(2) with their "
                         "covariance and attached to the laser keyframes nearest in stamp.");
  strata::merge::Options o;
  auto& app = tool.app();
  app.add_option("laser_graph", o.laser_graph, "Laser pose graph folder (SE(2), e.g. loopclose)")
      ->required();
  app.add_option("features", o.features, "Extract folder (RGB-D keyframes)")->required();
  app.add_option("log", o.log, "The log (wheel odometry)")->required();
  tool.AddOutOption(&o.out);
  o.threads = 0;
  tool.AddThreadsOption(&o.threads);
  strata::merge::OptionTable().AddFlags(app, &o);
  strata::merge::LoopOptionTable().AddFlags(app, &o.loops);
  return tool.Run(argc, argv, [&] {
    if (o.threads == 0) o.threads = strata::cli::DefaultThreads();
    const auto r = strata::merge::Run(o);
    std::cerr << "strata-merge: " << r.pairs.size() << " visual pairs, " << r.visual_edges
              << " edges merged into " << r.graph.nodes.size() << " laser nodes, " << r.loops.size()
              << " loops fused\n";
  });
}
