// strata-sim's options described once: its flags and the log manifest's "options" come from this
// table (common/options.h). The files given are inputs, not options.
#include "common/options.h"

#include "stages/sim/sim.h"

namespace strata::sim {

const cli::OptionTable<Options>& OptionTable() {
  using O = Options;
  static const cli::OptionTable<O> table = {
      {"", "--route", &O::route,
       "Drive this route (strata.sim_route v1 JSON) instead of the world's own",
       cli::kNotInManifest, CLI::ExistingFile},
      {"", "--moves", &O::moves,
       "Move furniture and objects (strata.sim_moves v1 JSON): the world rearranged, as a later "
       "session sees it",
       cli::kNotInManifest, CLI::ExistingFile},
      {"seed", "--seed", &O::seed, "Noise seed (textures and motion do not depend on it)"},
      {"max_duration_s", "--max-duration", &O::max_duration_s,
       "Cut the route after this many seconds (0 = the world's max_duration_s)"},
      {"camera_rate_hz", "--camera-rate", &O::camera_rate_hz,
       "RGB-D keyframe rate in Hz, up to the Kinect's 30 (0 = the world's, 5 by default); the "
       "manifest records the rate used"},
      {"no_rgbd", "--no-rgbd", &O::no_rgbd, "Laser and odometry only", cli::kFlag},
      {"grid_resolution_m", "--grid-resolution", &O::grid_resolution_m,
       "Resolution of the true occupancy grids, metres", cli::kValue, CLI::Range(0.01, 1.0)},
      {"", "--export-objects", &O::export_objects,
       "Write the world's object database to --out instead of a log",
       cli::kFlag | cli::kNotInManifest}};
  return table;
}

}  // namespace strata::sim
