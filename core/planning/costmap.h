#pragma once
// Costmaps for path planning, with nav2 costmap_2d semantics (values 0..255):
//   0        free
//   1..252   cost decaying with the distance to the nearest obstacle (inflation layer)
//   253      inscribed: the wheelchair centre here puts its footprint on an obstacle
//   254      lethal: an obstacle cell
//   255      unknown (only with UnknownSpace::kUnknownCost before inflation; never planned on)
//
// Inflation (nav2 InflationLayer::computeCost), with d the distance between cell centres:
//   d == 0                     -> 254
//   d <= inscribed radius      -> 253
//   d <= inflation radius      -> floor(252 * exp(-cost_scaling_factor * (d - inscribed)))
//   otherwise                  -> 0
// The inscribed radius is the footprint radius plus a padding. The default padding (one cell
// diagonal) makes the cell test exact for the continuous disc: a point anywhere in a cell
// whose cost is below 253 has its footprint disc clear of every obstacle cell's square.
//
// Lethal cells come from the occupancy grid (occupied cells, and unknown ones when asked) and
// from the point cloud's obstacle points whose height lies in the wheelchair's band: table tops
// and overhangs that the 2D laser plane misses.
//
// Cells are row-major with row 0 at the lowest y; `origin_m` is the lower-left corner of cell
// (0,0) (nav2's convention, as in formats/grid).
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

namespace strata::planning {

inline constexpr uint8_t kCostFree = 0;
inline constexpr uint8_t kCostMaxNonLethal = 252;
inline constexpr uint8_t kCostInscribed = 253;
inline constexpr uint8_t kCostLethal = 254;
inline constexpr uint8_t kCostUnknown = 255;

struct Cell {
  int x = 0;
  int y = 0;
  bool operator==(const Cell&) const = default;
};

// Where the cells are in the world.
struct GridFrame {
  double resolution_m = 0.05;
  Eigen::Vector2d origin_m = Eigen::Vector2d::Zero();  // lower-left corner of cell (0,0)
  int width = 0;
  int height = 0;

  size_t size() const { return static_cast<size_t>(width) * static_cast<size_t>(height); }
  bool Contains(const Cell& c) const { return c.x >= 0 && c.y >= 0 && c.x < width && c.y < height; }
  size_t Index(const Cell& c) const { return static_cast<size_t>(c.y) * width + c.x; }
  Cell CellOfIndex(size_t i) const {
    return {static_cast<int>(i % width), static_cast<int>(i / width)};
  }
  Eigen::Vector2d Center(const Cell& c) const {
    return origin_m + resolution_m * Eigen::Vector2d(c.x + 0.5, c.y + 0.5);
  }
  // The cell holding world point p (it may lie outside the grid: check Contains()).
  Cell CellAt(const Eigen::Vector2d& p) const;
};

enum class UnknownSpace {
  kLethal,       // unknown cells are obstacles (inflated like walls): the safe default
  kFree,         // unknown cells are free
  kUnknownCost,  // unknown cells are traversable at CostmapOptions::unknown_cost
};

struct CostmapOptions {
  double footprint_radius_m = 0.35;   // radius of the wheelchair's circular footprint
  double footprint_padding_m = -1.0;  // added to the radius; negative: one cell diagonal
  double inflation_radius_m = 1.0;    // distance from an obstacle where the cost reaches 0
  double cost_scaling_factor = 3.0;   // exponential decay rate of the cost, 1/m (nav2's)
  int occupied_threshold = 65;        // occupancy values >= this (0..100) are obstacles
  UnknownSpace unknown = UnknownSpace::kLethal;  // how unknown cells (-1) are treated
  uint8_t unknown_cost = 128;                    // cost of unknown cells with kUnknownCost (1..252)
  double obstacle_min_z_m = 0.05;  // cloud obstacle points below this height are ignored
  double obstacle_max_z_m = 1.5;   // ... and above this (the wheelchair with its user)

  // The radius used for the 253 band: footprint radius plus padding.
  double InscribedRadius(double resolution_m) const;
  // The cost BuildCostmap gives a cell whose centre is `distance_m` from the nearest obstacle
  // cell's centre (254 at 0, 253 up to the inscribed radius, the decay, 0 beyond the inflation
  // radius). Cells with a cost at most CostAtDistance(d) are at least about d from obstacles.
  uint8_t CostAtDistance(double distance_m, double resolution_m) const;
};

struct Costmap {
  GridFrame frame;
  std::vector<uint8_t> costs;     // row-major, row 0 = lowest y
  std::vector<uint8_t> obstacle;  // 1 where an obstacle is (occupied or cloud), 0 elsewhere and
                                  // in unknown space; empty: every lethal cell is an obstacle
  uint8_t at(const Cell& c) const { return costs[frame.Index(c)]; }
};

struct CostmapStats {
  size_t grid_lethal_cells = 0;     // lethal cells from the occupancy grid
  size_t cloud_points_in_band = 0;  // obstacle points inside the height band and the grid
  size_t cloud_lethal_cells = 0;    // cells lethal only because of cloud points
  size_t inscribed_cells = 0;       // cells at 253
};

// Builds the costmap from occupancy values (-1 unknown, 0..100; the formats/grid convention)
// and obstacle points (x, y, z in the grid's frame, z up from the floor). Throws Error on
// inconsistent sizes or options.
Costmap BuildCostmap(const GridFrame& frame, const std::vector<int8_t>& occupancy,
                     const std::vector<Eigen::Vector3f>& obstacle_points,
                     const CostmapOptions& options, CostmapStats* stats = nullptr);

// Exact Euclidean distance (metres, between cell centres) from every cell to the nearest cell
// with `source[i] != 0`; +inf where there is none. Felzenszwalb-Huttenlocher, O(cells).
std::vector<float> DistanceToSources(const GridFrame& frame, const std::vector<uint8_t>& source);

}  // namespace strata::planning
