#pragma once
// strata-bundle: gathers the outputs of the pipeline's stages into one map bundle folder
// (spec: stages/bundle/README.md): the layers under their bundle names, map.glb, previews,
// report.html, resources.json, and manifest.json (format "strata.bundle") written last.
#include <filesystem>
#include <string>
#include <vector>

#include "common/manifest.h"
#include "common/options.h"
#include "stages/bundle/sessions.h"

namespace strata::bundle {

inline constexpr const char* kFormat = "strata.bundle";
inline constexpr int kVersion = 1;

struct Options {
  // Stage output folders in pipeline order. Each must hold a complete manifest.json whose files'
  // SHA-256 match. When two stages provide a layer of the same name (e.g. the keyframe
  // trajectory of optimize and the dense trajectory of rasterize), the later folder wins.
  std::vector<std::filesystem::path> stages;
  std::filesystem::path out;         // the bundle folder
  size_t max_scene_points = 400000;  // map.glb decimates the cloud to this many points
  std::string name = "map";          // the name of the map, shown in the report
  // Several sessions (pipelines/sessions.mk): every session's log and work folder, in session
  // order, and the joint graph folder strata-align wrote (align.json): the manifest's
  // "sessions" (stages/bundle/sessions.h). Empty: a single-session bundle.
  std::vector<SessionSource> sessions;
  std::filesystem::path align;
  // strata-fleet's logs of the building that were not mapped (strata.fleet-left-out v1 JSON):
  // listed as the manifest's "left_out". Empty: none.
  std::filesystem::path left_out;
};

// One layer of the bundle: a file under its bundle name and what it is.
struct LayerSpec {
  const char* file;         // bundle file name, e.g. "grid.pgm"
  const char* layer;        // layer name in the manifest, e.g. "grid"
  const char* format;       // standard format, e.g. "PGM (P5)"
  const char* description;  // one line for people
};
// Every file a bundle can hold, in the order they are listed in the manifest.
const std::vector<LayerSpec>& Layers();

// The flags of Options with their help; the manifest's "options" holds max_scene_points (the name
// is the manifest's own "name"; the sessions, the joint graph and the left-out rows are inputs).
const cli::OptionTable<Options>& OptionTable();

void Run(const Options& options);

}  // namespace strata::bundle
