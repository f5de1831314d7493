#pragma once
// The bundle's layers read back into memory, for the views derived from them: the glTF scene,
// the previews and the report. Every reader is the format's own (formats/…).
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "common/manifest.h"
#include "formats/changes/changes.h"
#include "formats/grid/grid.h"
#include "formats/markers/markers.h"
#include "formats/trajectory/tum.h"
#include "stages/bundle/bundle.h"

namespace strata::bundle {

struct ViewPoint {
  Eigen::Vector3f p;
  uint8_t r, g, b;
  uint8_t label;  // 0 ground, 1 obstacle, 2 unlabelled (formats/gltf's scene labels)
};

struct LayersView {
  std::optional<grid::OccupancyGrid> grid;
  std::vector<ViewPoint> points;
  markers::MarkerSet markers;
  trajectory::Trajectory trajectory;
  // Later sessions' trajectories (trajectory.session<k>.tum), by ascending session index k.
  std::vector<std::pair<int, trajectory::Trajectory>> session_trajectories;
  // Accepted loop closures as segments between the optimised node positions.
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> loop_closures;
  // What changed between sessions (strata-changes), when the bundle has the layer.
  std::optional<changes::ChangeSet> changes;
};

// k of a later session's trajectory file "trajectory.session<k>.tum" (k >= 1), else 0.
int SessionOfTrajectory(const std::string& file);

// Reads the layers among `files` (bundle file name -> where it is now): grid.yaml (with its
// grid.pgm beside it), cloud.pcd, markers.json, trajectory.tum, trajectory.session<k>.tum,
// graph.g2o, changes.json.
LayersView LoadLayersView(const std::map<std::string, std::filesystem::path>& files);

// A file the bundle derives from its layers.
struct DerivedFile {
  std::string role, file, format, description, frame;
};

// Writes map.glb and preview.png into `dir`; returns what was written.
std::vector<DerivedFile> WriteDerivedFiles(const LayersView& view, const Options& options,
                                           const Json& metrics, const std::filesystem::path& dir);

// Writes report.html (pictures, metrics, timings) — outside the byte-identical promise.
void WriteReport(const LayersView& view, const Options& options, const Json& metrics,
                 const Json& resources, const std::filesystem::path& dir);

}  // namespace strata::bundle
