#pragma once
// Semantic markers: named places in the map (spec: formats/markers/README.md). A JSON file,
// format "strata.markers", version 1:
//
//   {"format": "strata.markers", "version": 1, "frame": "map", "units": {"length": "m"},
//    "markers": [{"name": "kitchen", "position": [1.5, -2.0, 0.0], "spread_m": 0.12,
//                 "observations": 4, "keyframes": [12, 40], "aliases": ["cooker"],
//                 "grid_pixel": [230, 118]}]}
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace strata::markers {

inline constexpr const char* kFormat = "strata.markers";
inline constexpr int kVersion = 1;

struct Marker {
  std::string name;                           // unique, non-empty, no leading/trailing spaces
  Eigen::Vector3d position;                   // metres, in MarkerSet::frame
  double spread_m = 0;                        // RMS distance of the observations to position
  int observations = 0;                       // how many detections were fused
  std::vector<int64_t> keyframes;             // ids of the keyframes that saw it
  std::vector<std::string> aliases;           // other names (voice commands), unique overall
  std::optional<Eigen::Vector2i> grid_pixel;  // (column, row) in the occupancy grid image
};

struct MarkerSet {
  std::string frame = "map";
  std::vector<Marker> markers;
};

// Reads and checks a markers file; every error names the file and the JSON pointer of the field
// (or the byte offset of a syntax error).
MarkerSet ReadMarkers(const std::filesystem::path& path);
// Checks the set (same rules as the reader) and writes it atomically; deterministic bytes.
void WriteMarkers(const std::filesystem::path& path, const MarkerSet& markers);

}  // namespace strata::markers
