#pragma once
// Inside formats/grid: map_server's file pair (PGM + YAML) as occupancy maps (map.cc) and
// costmaps (costmap.cc) both write and read it.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "formats/grid/grid.h"

namespace strata::grid::detail {

// A number as the YAML holds it ("%.9g", with a ".0" when it would read as an integer).
std::string FormatDouble(double v);

// Writes <stem>.pgm (top row first, the format and resolution in comments) and <stem>.yaml.
void WriteMapFiles(const GridGeometry& g, const std::vector<uint8_t>& bottom_up_pixels,
                   const std::string& format, int version, const std::string& mode,
                   const std::filesystem::path& dir, const std::string& stem);

struct LoadedMap {
  MapYaml yaml;
  GridGeometry geometry;
  std::vector<uint8_t> bottom_up;  // pixels, row 0 = lowest y
  std::filesystem::path image_path;
  size_t header_bytes = 0;  // bytes of the PGM before its pixels
};

// Reads the YAML and the PGM it names (inside the YAML's folder), flipped to rows bottom first.
LoadedMap LoadMapFiles(const std::filesystem::path& yaml_path);

// A grid of `geometry` with `cells` cells, all 0, to be filled from a loaded image.
OccupancyGrid EmptyGrid(const GridGeometry& geometry, size_t cells);

}  // namespace strata::grid::detail
