// strata-cloudfuse's options described once: its flags and the manifest's "options" come from
// these tables (common/options.h).
#include "common/options.h"

#include "stages/cloudfuse/cloudfuse.h"

namespace strata::cloudfuse {

// In the manifest's order; the manifest then says where the poses came from ("poses").
const cli::OptionTable<Options>& OptionTable() {
  using O = Options;
  using T = cli::OptionTable<O>;
  static const T table = {
      {"voxel_m", "--voxel-m", &O::voxel_m, "Voxel edge of the fused cloud, metres"},
      {"octomap", "--octomap", &O::octomap, "Build octomap.bt / octomap.ot"},
      {"octomap_resolution_m", "--octomap-resolution-m", &O::octomap_resolution_m,
       "OctoMap leaf size, metres"},
      {"octomap_max_range_m", "--octomap-max-range-m", &O::octomap_max_range_m,
       "OctoMap ray cut, metres"},
      {"outlier_k", "--outlier-k", &O::outlier_k, "Outlier removal neighbours"},
      {"outlier_std", "--outlier-std", &O::outlier_std, "Outlier removal std-dev multiplier"},
      {"normal_k", "--normal-k", &O::normal_k, "Neighbours for the normals"},
      {"up", "--up", T::Values(&O::up), "Map up direction (3 numbers)"},
      {"ground_normal_deg", "--ground-normal-deg", &O::ground_normal_deg,
       "Ground: normal within this of up"},
      {"ground_band_m", "--ground-band-m", &O::ground_band_m,
       "Ground: height within this of the floor"},
      {"floor_height_m", "--floor-height-m", &O::floor_height_m,
       "Floor height along up, metres (auto: estimated from the points)", cli::kAutoWhenNaN},
      {"floor_plane", "--floor-plane", &O::floor_plane,
       "Floor as a plane fitted to the upward points (RGB-D maps whose floor tilts with the "
       "drift), not a height"}};
  return table;
}

// Recorded only when the poses are a trajectory.
const cli::OptionTable<Options>& TrajectoryOptionTable() {
  using O = Options;
  static const cli::OptionTable<O> table = {
      {"max_pose_gap_s", "--max-pose-gap-s", &O::max_pose_gap_s,
       "Trajectory input: largest gap (s) to the poses around a keyframe's stamp"}};
  return table;
}

}  // namespace strata::cloudfuse
