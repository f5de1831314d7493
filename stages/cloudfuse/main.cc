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
  app.add_option("--voxel-m", o.voxel_m, "Voxel edge of the fused cloud, metres");
  app.add_option("--octomap-resolution-m", o.octomap_resolution_m, "OctoMap leaf size, metres");
  app.add_option("--octomap-max-range-m", o.octomap_max_range_m, "OctoMap ray cut, metres");
  app.add_option("--octomap", o.octomap, "Build octomap.bt / octomap.ot");
  app.add_option("--outlier-k", o.outlier_k, "Outlier removal neighbours");
  app.add_option("--outlier-std", o.outlier_std, "Outlier removal std-dev multiplier");
  app.add_option("--normal-k", o.normal_k, "Neighbours for the normals");
  std::vector<double> up = {0, 0, 1};
  app.add_option("--up", up, "Map up direction (3 numbers)")->expected(3);
  app.add_option("--ground-normal-deg", o.ground_normal_deg, "Ground: normal within this of up");
  app.add_option("--ground-band-m", o.ground_band_m, "Ground: height within this of the floor");
  app.add_option("--floor-height-m", o.floor_height_m,
                 "Floor height along up (default: estimated)");
  app.add_option("--floor-plane", o.floor_plane,
                 "Floor as a plane fitted to the upward points (RGB-D maps whose floor tilts "
                 "with the drift), not a height")
      ->capture_default_str();
  app.add_option("--max-pose-gap-s", o.max_pose_gap_s,
                 "Trajectory input: largest gap (s) to the poses around a keyframe's stamp");
  tool.AddThreadsOption(&o.threads);
  return tool.Run(argc, argv, [&] {
    auto pairs = strata::cli::PathPairs(inputs, "POSES EXTRACT");
    std::tie(o.graph, o.features) = pairs.front();
    o.sessions.assign(pairs.begin() + 1, pairs.end());
    o.up = Eigen::Vector3d(up[0], up[1], up[2]);
    const auto s = strata::cloudfuse::Run(o);
    std::cerr << "strata-cloudfuse: " << s.nodes << " nodes, " << s.input_points << " points -> "
              << s.points << " (" << s.ground << " ground, " << s.obstacle << " obstacle)";
    if (s.unplaced > 0) std::cerr << "; " << s.unplaced << " keyframes without a pose left out";
    std::cerr << "\n";
  });
}
