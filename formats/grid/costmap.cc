// Costmaps (strata.costmap, nav2 raw mode) as map_server's file pair.
#include <algorithm>

#include "common/error.h"
#include "formats/grid/map_files.h"

namespace strata::grid {
namespace fs = std::filesystem;

int8_t OccupancyOfCost(uint8_t cost) {
  if (cost == kCostFree) return 0;
  if (cost == kCostInscribed) return kCostmapCellInscribed;
  if (cost == kCostLethal) return kCostmapCellLethal;
  if (cost == kCostUnknown) return kUnknown;
  return static_cast<int8_t>(1 + (97 * (cost - 1)) / 251);
}

void WriteCostmap(const Costmap& costmap, const fs::path& dir, const std::string& stem) {
  const GridGeometry& g = costmap.geometry;
  if (costmap.costs.size() != static_cast<size_t>(g.width) * std::max(g.height, 0)) {
    throw Error("costmap: cell count does not match its size");
  }
  std::vector<uint8_t> pixels(costmap.costs.size());
  for (size_t i = 0; i < pixels.size(); ++i) {
    const int8_t cell = OccupancyOfCost(costmap.costs[i]);
    pixels[i] = cell < 0 ? kCostmapPixelUnknown : static_cast<uint8_t>(cell);
  }
  detail::WriteMapFiles(g, pixels, kCostmapFormat, kCostmapVersion, "raw", dir, stem);
}

OccupancyGrid ReadCostmap(const fs::path& yaml_path) {
  const detail::LoadedMap m = detail::LoadMapFiles(yaml_path);
  if (m.yaml.format != kCostmapFormat) {
    throw ErrorAtLine(yaml_path, 1,
                      std::string("expected the format line '# ") + kCostmapFormat + " " +
                          std::to_string(kCostmapVersion) + "'" +
                          (m.yaml.format.empty() ? "" : ", found '" + m.yaml.format + "'"));
  }
  if (m.yaml.version != kCostmapVersion) {
    throw ErrorAtLine(
        yaml_path, 1,
        std::string(kCostmapFormat) + " version " + std::to_string(m.yaml.version) +
            " is not read by this build (it reads " + std::to_string(kCostmapVersion) +
            (m.yaml.version == 1
                 ? "; version 1 held costmap_2d costs 0..255, which nav2's raw mode loads as "
                   "unknown above 100: re-run the stage that wrote it)"
                 : ")"));
  }
  if (m.yaml.mode != "raw") throw ErrorInFile(yaml_path, "expected a costmap in mode raw");
  OccupancyGrid grid = detail::EmptyGrid(m.geometry, m.bottom_up.size());
  for (size_t i = 0; i < grid.cells.size(); ++i) {
    const uint8_t v = m.bottom_up[i];
    if (v > 100 && v != kCostmapPixelUnknown) {
      // Byte offset in the PGM: its header, then the rows top first.
      const size_t row = i / grid.width, col = i % grid.width;
      const size_t image_index = (grid.height - 1 - row) * grid.width + col;
      throw ErrorAtOffset(m.image_path, m.header_bytes + image_index,
                          "costmap pixel " + std::to_string(v) +
                              ": expected 0..100 (nav2 OccupancyGrid values) or 255 (unknown)");
    }
    grid.cells[i] = LoadPixel(v, m.yaml);
  }
  return grid;
}

}  // namespace strata::grid
