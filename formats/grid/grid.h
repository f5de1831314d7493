#pragma once
// Occupancy grids as nav2 map_server loads them (PGM P5 + YAML), costmaps in nav2 costmap_2d
// values, and float layers in OpenEXR. Spec: formats/grid/README.md.
//
// Cell (0,0) is the lower-left cell; `origin_m` is the world position of its lower-left corner
// (nav2's `origin`). Rows grow with y: row 0 is the lowest y. PGM and EXR images store the
// highest row first (image row 0 = top), as map_server expects; the readers and writers flip.
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace strata::grid {

inline constexpr const char* kFormat = "strata.grid";
inline constexpr int kVersion = 1;
inline constexpr const char* kCostmapFormat = "strata.costmap";
// strata.costmap 2: pixels in nav2 OccupancyGrid values (0..100, 255 unknown), which map_server's
// raw mode loads as they are. Version 1 held costmap_2d costs (0..255), which raw mode loaded as
// unknown above 100 (every lethal and inscribed cell); it is refused by name.
inline constexpr int kCostmapVersion = 2;
inline constexpr const char* kLayerFormat = "strata.grid_layer";

// Largest side and cell count a reader accepts (a 60-minute log at 0.05 m is far below).
inline constexpr int64_t kMaxSide = 1 << 16;
inline constexpr int64_t kMaxCells = int64_t{1} << 30;

// Values of an occupancy cell.
inline constexpr int8_t kUnknown = -1;
inline constexpr int8_t kFree = 0;
inline constexpr int8_t kOccupied = 100;

// Pixel values of the trinary PGM (nav2 map_saver's).
inline constexpr uint8_t kPixelOccupied = 0;
inline constexpr uint8_t kPixelFree = 254;
inline constexpr uint8_t kPixelUnknown = 205;

// Thresholds written into the YAML. free_thresh is 0.196, not nav2's default 0.25: with 0.25 an
// unknown pixel (205, p = 50/255 = 0.196) loads as free (fixed in nav2 PR #5278 the same way).
inline constexpr double kOccupiedThresh = 0.65;
inline constexpr double kFreeThresh = 0.196;
// Thresholds that turn a cell (0..100) into a pixel when saving (nav2 map_saver's defaults):
// cell <= 25 free, cell >= 65 occupied, else unknown.
inline constexpr int kSaveFreeCell = 25;
inline constexpr int kSaveOccupiedCell = 65;

// The geometry shared by every layer.
struct GridGeometry {
  double resolution_m = 0.05;
  Eigen::Vector2d origin_m = Eigen::Vector2d::Zero();
  int width = 0;
  int height = 0;
  bool operator==(const GridGeometry&) const = default;
};

struct OccupancyGrid {
  double resolution_m = 0.05;
  Eigen::Vector2d origin_m = Eigen::Vector2d::Zero();  // lower-left corner of cell (0,0)
  int width = 0;
  int height = 0;
  std::vector<int8_t> cells;  // row-major, row 0 = lowest y; -1 unknown, 0..100 percent

  int8_t& at(int x, int y) { return cells[static_cast<size_t>(y) * width + x]; }
  int8_t at(int x, int y) const { return cells[static_cast<size_t>(y) * width + x]; }
  GridGeometry geometry() const { return {resolution_m, origin_m, width, height}; }
};

// nav2 costmap_2d costs: 0 free, 1..252 decaying cost near obstacles, 253 inscribed (the robot
// centre here collides), 254 lethal (an obstacle), 255 unknown.
inline constexpr uint8_t kCostFree = 0;
inline constexpr uint8_t kCostInscribed = 253;
inline constexpr uint8_t kCostLethal = 254;
inline constexpr uint8_t kCostUnknown = 255;

struct Costmap {
  GridGeometry geometry;
  std::vector<uint8_t> costs;  // row-major, row 0 = lowest y
  uint8_t at(int x, int y) const { return costs[static_cast<size_t>(y) * geometry.width + x]; }
};

// nav2 OccupancyGrid values of a costmap (what nav2_costmap_2d's Costmap2DPublisher publishes and
// what costmap.pgm holds): 0 free, 1..98 the scaled decaying cost, 99 inscribed, 100 lethal,
// -1 unknown.
inline constexpr int8_t kCostmapCellInscribed = 99;
inline constexpr int8_t kCostmapCellLethal = 100;
// The PGM pixel of an unknown cell: map_server's raw mode loads every pixel above 100 as -1.
inline constexpr uint8_t kCostmapPixelUnknown = 255;
// Costmap2DPublisher's translation table: 0 -> 0, 1..252 -> 1 + 97 (c - 1) / 251 (integer
// division, so 1..98), 253 -> 99, 254 -> 100, 255 -> -1.
int8_t OccupancyOfCost(uint8_t cost);

// A float layer (e.g. occupancy probability), row 0 = lowest y.
struct FloatLayer {
  GridGeometry geometry;
  std::string channel = "probability";
  std::vector<float> values;
};

// ---- PGM (binary P5, maxval 255) ----
struct PgmImage {
  int width = 0;
  int height = 0;
  std::vector<std::string> comments;  // text after '#', in order
  std::vector<uint8_t> pixels;        // row-major, row 0 = top
};
std::string EncodePgm(const PgmImage& image);
// Refuses a wrong magic, a maxval other than 255, absurd sizes (before allocating) and
// truncated or trailing pixel data, naming the byte offset.
PgmImage DecodePgm(std::string_view bytes, const std::filesystem::path& name);
PgmImage ReadPgm(const std::filesystem::path& path);

// ---- nav2 map YAML ----
struct MapYaml {
  std::string image;  // path of the image, relative to the YAML's folder
  std::string mode = "trinary";
  double resolution = 0.05;
  double origin[3] = {0, 0, 0};
  int negate = 0;
  double occupied_thresh = kOccupiedThresh;
  double free_thresh = kFreeThresh;
  std::string format;  // our "# strata.grid 1" comment line, if any
  int version = 0;
  int image_line = 0;  // line of the `image` key (for error messages), 0 when not parsed
};
std::string EncodeMapYaml(const MapYaml& yaml);
// Parses the map_server keys (unknown keys ignored, as map_server does); each missing or
// malformed value is an error naming the line.
MapYaml DecodeMapYaml(std::string_view text, const std::filesystem::path& name);

// The trinary pixel of an occupancy value (nav2 map_saver's rule with the thresholds above).
uint8_t TrinaryPixel(int8_t cell);
// nav2 map_server's loading rule for one pixel: p = (255 - v) / 255 (negate 0), or v / 255
// (negate 1); trinary: p > occupied_thresh -> 100, p < free_thresh -> 0, else -1; raw: v when
// v <= 100, else -1 (map_io.cpp keeps only 0..100 in raw mode).
int8_t LoadPixel(uint8_t pixel, const MapYaml& yaml);

// Writes `stem`.pgm and `stem`.yaml (e.g. out/grid.pgm + out/grid.yaml), each atomically.
void WriteMap(const OccupancyGrid& grid, const std::filesystem::path& dir, const std::string& stem);
// Loads a map YAML and its image under map_server's rules (only yaw 0 origins). The image path
// must be relative and stay inside the YAML's folder (no absolute path, no '..' escape).
OccupancyGrid ReadMap(const std::filesystem::path& yaml_path);

// Costmap as `stem`.pgm + `stem`.yaml in nav2's raw mode (`strata.costmap` 2): each cost
// translated by OccupancyOfCost, pixel = that value (0..100), 255 for unknown; top row first.
void WriteCostmap(const Costmap& costmap, const std::filesystem::path& dir,
                  const std::string& stem);
// Loads a costmap as map_server's raw mode does: cells 0..100 (OccupancyOfCost's values), -1
// unknown. Refuses a YAML that is not `strata.costmap` 2 (version 1 by name), a mode other than
// raw, and a pixel a costmap never holds (101..254), naming the byte offset.
OccupancyGrid ReadCostmap(const std::filesystem::path& yaml_path);

// ---- OpenEXR float layer (one FLOAT channel, top row first, attributes strata.format,
// strata.version, strata.resolution_m, strata.origin_x_m, strata.origin_y_m) ----
void WriteLayerExr(const FloatLayer& layer, const std::filesystem::path& path);
FloatLayer ReadLayerExr(const std::filesystem::path& path);

// Checks a geometry a reader is about to allocate for.
void CheckGeometry(const GridGeometry& g, const std::filesystem::path& name);

}  // namespace strata::grid
