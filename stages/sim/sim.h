#pragma once
// strata-sim: a deterministic wheelchair log (2D laser, wheel odometry, Kinect RGB-D) with full
// ground truth, rendered by ray casting a world description (stages/sim/README.md).
//
//   DIR/manifest.json, odometry.txt, scans.bin, rgbd.txt, rgbd/…, groundtruth.tum   the log v1
//   DIR/objects/…          the object database of the world's objects (as --export-objects)
//   DIR/truth/…            trajectory.tum, grid.pgm/.yaml, obstacles.pgm/.yaml, objects.json,
//                          world.json (the world file used), manifest.json
//
// Same world, seed and options give the same bytes for any --threads.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "common/options.h"
#include "stages/sim/world.h"

namespace strata::sim {

struct Options {
  std::filesystem::path world;  // world description (strata.world v1)
  std::filesystem::path route;  // another route through it (strata.sim_route v1; empty: own)
  std::filesystem::path moves;  // furniture and objects moved (strata.sim_moves v1; empty: none)
  std::filesystem::path out;    // folder to write (the log, or the object database)
  uint64_t seed = 1;            // noise seed; textures and motion do not depend on it
  int threads = 0;              // worker threads for rendering (0 = all cores)
  double max_duration_s = 0;    // cut the route here (0 = the world's max_duration_s)
  double camera_rate_hz = 0;    // RGB-D keyframe rate (0 = the world's, default 5 Hz)
  bool no_rgbd = false;         // laser and odometry only
  bool export_objects = false;  // write the object database to `out` instead of a log
  double grid_resolution_m = 0.05;  // resolution of the true occupancy grids
};

// The flags and the log manifest's "options" (stages/sim/options.cc).
const cli::OptionTable<Options>& OptionTable();

// Simulates the log and its ground truth into options.out (the log's manifest is written last).
// Progress lines go to stderr prefixed by `progress_tool`; empty = silent.
void Run(const Options& options, const std::string& progress_tool = "");

// Writes the object database of `world`: a folder per object (slug of its name) holding
// reference.png (the printed face, exactly the texture the renderer uses) and object.json
// (name, aliases, physical size), then manifest.json ("strata.object_db" v1) last.
void ExportObjects(const World& world, const std::filesystem::path& world_file,
                   const std::filesystem::path& dir);

// "Fox robot" -> "fox_robot".
std::string Slug(const std::string& name);

}  // namespace strata::sim
