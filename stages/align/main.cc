// strata-align --session LOG GRAPH [--session LOG GRAPH]... --out DIR: the sessions in one map
// frame (global branch-and-bound search of submaps, verified by agreement), as a joint graph.
#include <string>
#include <utility>
#include <vector>

#include "common/cli.h"
#include "stages/align/align.h"

int main(int argc, char** argv) {
  strata::cli::Tool tool(
      "strata-align",
      "Finds where each later session lies in the map of the earlier ones (no initial guess) and "
      "writes the joint pose graph with inter-session loop edges and align.json.");
  strata::align::Options o;
  std::vector<std::pair<std::string, std::string>> sessions;
  CLI::App& app = tool.app();
  app.add_option("--session", sessions,
                 "LOG GRAPH: a session's strata log folder and its optimised graph folder "
                 "(work/optimize); repeated, the first one's frame is the map frame")
      ->required();
  tool.AddOutOption(&o.out);
  app.add_option("--submap-nodes", o.submap_nodes, "Keyframes per submap, at most")
      ->capture_default_str();
  app.add_option("--submap-length", o.submap_length_m, "Trajectory a submap spans, at most, m")
      ->capture_default_str();
  app.add_option("--max-range", o.max_range_m, "Beams beyond are not used, m")
      ->capture_default_str();
  app.add_option("--resolution", o.resolution_m, "Map likelihood field cell, m")
      ->capture_default_str();
  app.add_option("--sigma", o.sigma_m, "Likelihood field kernel, m")->capture_default_str();
  app.add_option("--depth", o.branch_and_bound_depth, "Branch-and-bound levels")
      ->capture_default_str();
  app.add_option("--global-resolution", o.global_resolution_m,
                 "Coarse likelihood field cell of the global search, m")
      ->capture_default_str();
  app.add_option("--global-sigma", o.global_sigma_m, "Coarse likelihood field kernel, m")
      ->capture_default_str();
  app.add_option("--global-voxel", o.global_voxel_m, "Submap thinning for the global search, m")
      ->capture_default_str();
  app.add_option("--search-voxel", o.search_voxel_m,
                 "Submap thinning for the searches on the fine field, m")
      ->capture_default_str();
  app.add_option("--refine-voxel", o.refine_voxel_m, "Submap thinning for the refinement, m")
      ->capture_default_str();
  app.add_option("--angular-step", o.angular_step_rad,
                 "Heading step of the search, rad (0: one cell at the farthest point)")
      ->capture_default_str();
  app.add_option("--min-points", o.min_points, "Submaps with fewer points are not searched")
      ->capture_default_str();
  app.add_option("--min-score", o.min_score, "Minimum match score")->capture_default_str();
  app.add_option("--min-hit-ratio", o.min_hit_ratio, "Minimum fraction of points on surfaces")
      ->capture_default_str();
  app.add_option("--degenerate-ratio", o.degenerate_ratio,
                 "Hessian eigenvalue ratio below which a match is degenerate (it does not vote)")
      ->capture_default_str();
  app.add_option("--query-stride", o.query_stride,
                 "Once aligned, every n-th keyframe is searched near its place for more "
                 "inter-session edges (0: none)")
      ->capture_default_str();
  app.add_option("--min-support", o.min_support, "Submaps that must agree on a transform (N)")
      ->capture_default_str();
  app.add_option("--consistency-m", o.consistency_m, "Agreement tolerance, m")
      ->capture_default_str();
  app.add_option("--consistency-rad", o.consistency_rad, "Agreement tolerance, rad")
      ->capture_default_str();
  app.add_option("--consistency-per-m", o.consistency_per_m,
                 "Agreement tolerance growth per metre of the session's trajectory, m/m")
      ->capture_default_str();
  app.add_option("--consistency-rad-per-m", o.consistency_rad_per_m,
                 "Agreement tolerance growth per metre of the session's trajectory, rad/m")
      ->capture_default_str();
  app.add_option("--max-consistency-m", o.max_consistency_m, "Agreement tolerance cap, m")
      ->capture_default_str();
  app.add_option("--max-consistency-rad", o.max_consistency_rad, "Agreement tolerance cap, rad")
      ->capture_default_str();
  app.add_option("--local-window-m", o.local_window_m,
                 "The other submaps are searched this near the agreed place, m")
      ->capture_default_str();
  app.add_option("--local-window-rad", o.local_window_rad,
                 "...and within this of the agreed heading, rad")
      ->capture_default_str();
  app.add_option("--information-scale", o.information_scale, "Fit curvature to information")
      ->capture_default_str();
  tool.AddThreadsOption(&o.threads);
  return tool.Run(argc, argv, [&] {
    for (const auto& [log, graph] : sessions) o.sessions.push_back({log, graph});
    strata::align::Run(o, tool.name());
  });
}
