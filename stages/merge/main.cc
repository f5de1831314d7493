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
  app.add_option("--visual-window", o.visual.window, "Keyframes each keyframe is matched with");
  app.add_option("--icp", o.visual.icp, "Refine pairs by ICP on the node clouds")
      ->capture_default_str();
  app.add_option("--icp-voxel", o.visual.icp_options.voxel_m, "GICP's voxel subsampling, m");
  app.add_option("--icp-max-gap", o.visual.icp_max_gap,
                 "ICP only for pairs at most this many keyframes apart");
  app.add_option("--ransac-iterations", o.visual.ransac_iterations, "RANSAC samples at most");
  app.add_option("--min-inliers", o.visual.min_inliers, "Fewer RANSAC inliers: pair refused");
  app.add_option("--inlier-threshold-m", o.visual.inlier_threshold_m, "RANSAC inlier distance");
  app.add_option("--max-stamp-gap-s", o.max_stamp_gap_s,
                 "A keyframe farther than this from every laser node is not merged");
  app.add_option("--visual-information-scale", o.information_scale,
                 "Extra factor on the merged edges' information");
  app.add_option("--visual-loops", o.visual_loops,
                 "Visual loops: a strata-loopclose --sensor visual folder made without a front end "
                 "(EXTRACT EXTRACT), moved onto the laser keyframes");
  auto& l = o.loops;
  app.add_option("--loop-check", l.enabled,
                 "Check each loop by the other sensor, solve robustly, write loops.json")
      ->capture_default_str();
  app.add_option("--loop-agree-m", l.agree_m, "The other sensor's fit within this: agreement, m")
      ->capture_default_str();
  app.add_option("--loop-agree-rad", l.agree_rad, "... and within this, rad")
      ->capture_default_str();
  app.add_option("--loop-hit-ratio", l.agree_hit_ratio,
                 "Laser check: share of scan points on surfaces a fit needs")
      ->capture_default_str();
  app.add_option("--loop-view-overlap", l.min_view_overlap,
                 "Camera check: share of points the other view should see for a failed match to "
                 "contradict")
      ->capture_default_str();
  app.add_option("--variance-components", o.variance_components,
                 "Scale each sensor's information by its variance component (needs --loop-check)")
      ->capture_default_str();
  return tool.Run(argc, argv, [&] {
    if (o.threads == 0) o.threads = strata::cli::DefaultThreads();
    const auto r = strata::merge::Run(o);
    std::cerr << "strata-merge: " << r.pairs.size() << " visual pairs, " << r.visual_edges
              << " edges merged into " << r.graph.nodes.size() << " laser nodes, " << r.loops.size()
              << " loops fused\n";
  });
}
