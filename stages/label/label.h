#pragma once
// strata-label: semantic markers. Every RGB-D keyframe of a log is searched for every object of
// the database (stages/label/detector.h); a detection's centroid comes from the depth inside its
// outline, goes to the map frame through the optimised trajectory, and the detections of an
// object over all keyframes are fused into one marker (stages/label/geometry.h).
//
//   strata-label build-db DB_FOLDER --out DIR         object database -> DIR/objects.odb
//   strata-label LOG_DIR TRAJECTORY.tum --db DIR [--grid grid.yaml] --out DIR
//                                                     -> DIR/markers.json, detections.json
//   strata-label LOG_0 TRAJ_0 LOG_1 TRAJ_1 ... --db DIR --out DIR
//       several sessions of one building, each log with its trajectory in one map frame: the
//       detections of every session are fused together, so an object seen in several sessions
//       becomes one marker
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "common/options.h"
#include "common/progress.h"
#include "stages/label/detector.h"
#include "stages/label/features.h"
#include "stages/label/geometry.h"

namespace strata::label {

inline constexpr const char* kTool = "strata-label";
inline constexpr const char* kFormat = "strata.labels";  // the output folder's manifest
inline constexpr int kLabelsVersion = 1;
inline constexpr const char* kDetectionsFormat = "strata.label_detections";

struct BuildDbOptions {
  std::filesystem::path folder;  // a sub-folder per object (formats/objectdb/README.md)
  std::filesystem::path out;     // output folder: objects.odb, then manifest.json
  ReferenceFeatureOptions features;
};

// The flags of `build-db` and its manifest's "options" after the levels (stages/label/options.cc).
const cli::OptionTable<BuildDbOptions>& BuildDbOptionTable();

// Builds the feature file and its manifest; returns the database written.
objectdb::Database RunBuildDb(const BuildDbOptions& options);

// Reads a built database: a folder with manifest.json (strata.objectdb) or an objects.odb file.
objectdb::Database LoadDatabase(const std::filesystem::path& dir_or_file);

struct Options {
  std::filesystem::path log;         // input log folder (formats/log) with RGB-D frames
  std::filesystem::path trajectory;  // optimised map_from_base (TUM), e.g. strata-optimize's
  std::filesystem::path db;          // built object database (strata-label build-db)
  std::filesystem::path grid;        // optional occupancy grid YAML: adds grid pixels
  std::filesystem::path out;         // output folder; its manifest is written last
  int every_n = 1;                   // search every N-th RGB-D frame
  // First search every `search_every_n`-th frame (rounded up to a multiple of every_n), then the
  // frames within search_every_n frames of each frame with a detection, again from the new
  // ones, until no frame is added: every run of frames seeing an object that holds a first-pass
  // frame is searched whole (across up to search_every_n - 1 frames where the object was
  // missed), the frames with nothing near it are not. 1 = every frame.
  int search_every_n = 4;
  double max_pose_gap_s = 0.5;  // frames farther than this from a trajectory pose: skipped
  int threads = 0;              // worker threads (0 = all cores); output never depends on it
  // Sessions 1, 2, ...: (log folder, its trajectory in session 0's map frame; `log` and
  // `trajectory` are session 0's).
  std::vector<std::pair<std::filesystem::path, std::filesystem::path>> sessions;
  // The detector; keyframes are searched upsampled 2x (small objects at Kinect resolution:
  // the five simulated objects are found in about twice as many frames as at 1x).
  DetectorOptions detector = [] {
    DetectorOptions d;
    d.scene.upsample = 2.0;
    return d;
  }();
  CentroidOptions centroid;
  FusionOptions fusion;
  // A detection's outline measured on its depth plane must match the object's known face size
  // (object.json) within this factor; 0 disables the check.
  double max_size_ratio = 1.5;
  bool progress = true;  // progress lines on stderr
};

// The flags and the manifest's "options" (stages/label/options.cc).
const cli::OptionTable<Options>& OptionTable();

struct Summary {
  int frames = 0;      // frames searched
  int skipped = 0;     // frames without a pose
  int detections = 0;  // accepted detections (with a centroid)
  int markers = 0;
};

Summary Run(const Options& options);

}  // namespace strata::label
