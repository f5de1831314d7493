// Occupancy maps as map_server's file pair (trinary PGM + YAML), and the pair's reading and writing
// that costmaps (costmap.cc) share.
#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "common/file_io.h"
#include "formats/grid/map_files.h"

namespace strata::grid {
namespace fs = std::filesystem;

uint8_t TrinaryPixel(int8_t cell) {
  // map_saver: cell < 0 or > 100 unknown; cell <= free*100 free; cell >= occ*100 occupied.
  if (cell < 0 || cell > 100) return kPixelUnknown;
  if (cell <= kSaveFreeCell) return kPixelFree;
  if (cell >= kSaveOccupiedCell) return kPixelOccupied;
  return kPixelUnknown;
}

int8_t LoadPixel(uint8_t pixel, const MapYaml& yaml) {
  if (yaml.mode == "raw") return pixel <= 100 ? static_cast<int8_t>(pixel) : kUnknown;
  const double shade = pixel / 255.0;
  const double p = yaml.negate ? shade : 1.0 - shade;
  if (p > yaml.occupied_thresh) return kOccupied;
  if (p < yaml.free_thresh) return kFree;
  if (yaml.mode == "trinary") return kUnknown;
  // scale
  return static_cast<int8_t>(
      std::rint(99.0 * (p - yaml.free_thresh) / (yaml.occupied_thresh - yaml.free_thresh)));
}

namespace detail {
namespace {

PgmImage FlipToImage(const GridGeometry& g, const std::vector<uint8_t>& bottom_up,
                     std::vector<std::string> comments) {
  PgmImage image;
  image.width = g.width;
  image.height = g.height;
  image.comments = std::move(comments);
  image.pixels.resize(bottom_up.size());
  for (int row = 0; row < g.height; ++row) {
    std::copy_n(bottom_up.begin() + static_cast<size_t>(row) * g.width, g.width,
                image.pixels.begin() + static_cast<size_t>(g.height - 1 - row) * g.width);
  }
  return image;
}

std::string StemPgm(const std::string& stem) { return stem + ".pgm"; }

}  // namespace

void WriteMapFiles(const GridGeometry& g, const std::vector<uint8_t>& bottom_up_pixels,
                   const std::string& format, int version, const std::string& mode,
                   const fs::path& dir, const std::string& stem) {
  CheckGeometry(g, dir / (stem + ".yaml"));
  const PgmImage image = FlipToImage(
      g, bottom_up_pixels,
      {format + " " + std::to_string(version), "resolution_m " + FormatDouble(g.resolution_m)});
  WriteFileAtomic(dir / StemPgm(stem), EncodePgm(image));
  MapYaml y;
  y.image = StemPgm(stem);
  y.mode = mode;
  y.resolution = g.resolution_m;
  y.origin[0] = g.origin_m.x();
  y.origin[1] = g.origin_m.y();
  y.origin[2] = 0.0;
  y.format = format;
  y.version = version;
  WriteFileAtomic(dir / (stem + ".yaml"), EncodeMapYaml(y));
}

LoadedMap LoadMapFiles(const fs::path& yaml_path) {
  LoadedMap m;
  m.yaml = DecodeMapYaml(ReadFileText(yaml_path, 1 << 20), yaml_path);
  if (m.yaml.origin[2] != 0.0)
    throw ErrorInFile(yaml_path, "only origins with yaw 0 are supported");
  fs::path image_path;
  try {
    image_path = ResolveInside(yaml_path.parent_path(), m.yaml.image, yaml_path);
  } catch (const Error& e) {
    // ResolveInside names the file; say which line.
    const std::string what = e.what();
    const std::string prefix = yaml_path.string() + ": ";
    throw ErrorAtLine(yaml_path, m.yaml.image_line,
                      "image " + (what.rfind(prefix, 0) == 0 ? what.substr(prefix.size()) : what));
  }
  const PgmImage image = ReadPgm(image_path);
  m.image_path = image_path;
  m.header_bytes = static_cast<size_t>(fs::file_size(image_path)) - image.pixels.size();
  m.geometry = {m.yaml.resolution, {m.yaml.origin[0], m.yaml.origin[1]}, image.width, image.height};
  m.bottom_up.resize(image.pixels.size());
  for (int row = 0; row < image.height; ++row) {
    std::copy_n(image.pixels.begin() + static_cast<size_t>(image.height - 1 - row) * image.width,
                image.width, m.bottom_up.begin() + static_cast<size_t>(row) * image.width);
  }
  return m;
}

OccupancyGrid EmptyGrid(const GridGeometry& geometry, size_t cells) {
  OccupancyGrid grid;
  grid.resolution_m = geometry.resolution_m;
  grid.origin_m = geometry.origin_m;
  grid.width = geometry.width;
  grid.height = geometry.height;
  grid.cells.resize(cells);
  return grid;
}

}  // namespace detail

void WriteMap(const OccupancyGrid& grid, const fs::path& dir, const std::string& stem) {
  if (grid.cells.size() != static_cast<size_t>(grid.width) * std::max(grid.height, 0)) {
    throw Error("grid: " + std::to_string(grid.cells.size()) + " cells for " +
                std::to_string(grid.width) + " x " + std::to_string(grid.height));
  }
  std::vector<uint8_t> pixels(grid.cells.size());
  for (size_t i = 0; i < pixels.size(); ++i) pixels[i] = TrinaryPixel(grid.cells[i]);
  detail::WriteMapFiles(grid.geometry(), pixels, kFormat, kVersion, "trinary", dir, stem);
}

OccupancyGrid ReadMap(const fs::path& yaml_path) {
  const detail::LoadedMap m = detail::LoadMapFiles(yaml_path);
  OccupancyGrid grid = detail::EmptyGrid(m.geometry, m.bottom_up.size());
  for (size_t i = 0; i < grid.cells.size(); ++i) grid.cells[i] = LoadPixel(m.bottom_up[i], m.yaml);
  return grid;
}

}  // namespace strata::grid
