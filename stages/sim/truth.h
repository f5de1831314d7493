#pragma once
// Ground truth derived from the world: occupancy grids rasterised from the geometry, and the
// writers of the truth files (TUM trajectory, nav2 PGM+YAML grids, object positions).
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/geometry/pose2.h"
#include "stages/sim/scene.h"
#include "stages/sim/world.h"

namespace strata::sim {

// Cell values as formats/grid: -1 unknown, 0 free, 100 occupied. Row 0 is the lowest y.
struct TruthGrid {
  double resolution_m = 0.05;
  Eigen::Vector2d origin_m = Eigen::Vector2d::Zero();  // lower-left corner of cell (0, 0)
  int width = 0, height = 0;
  std::vector<int8_t> cells;
  int8_t at(int x, int y) const { return cells[static_cast<size_t>(y) * width + x]; }
  // Cell holding a world point, or false when outside.
  bool CellOf(const Eigen::Vector2d& p, int* x, int* y) const;
};

// Occupied: a cell any part of which (4 x 4 samples) lies inside a solid overlapping the height
// band [z_lo, z_hi]. Free: the other cells reachable from `start` (4-connected). Unknown: the
// rest (outside the building, closed rooms).
TruthGrid RasterizeGrid(const Scene& scene, double resolution_m, double z_lo, double z_hi,
                        const Eigen::Vector2d& start);

// nav2 map_server files: `pgm` (P5, trinary 0/254/205, top row = highest y, a comment naming
// the format and version) and `yaml` beside it.
void WriteGridFiles(const TruthGrid& grid, const std::filesystem::path& pgm,
                    const std::filesystem::path& yaml, const std::string& comment);

struct StampedPose {
  double stamp = 0.0;
  Pose2 pose;
};
// TUM trajectory "stamp tx ty tz qx qy qz qw" with a header comment.
void WriteTum(const std::filesystem::path& path, const std::vector<StampedPose>& poses,
              const std::string& comment);

// The name of the room (World::rooms) containing a point, or "".
std::string RoomAt(const World& world, const Eigen::Vector2d& p);

}  // namespace strata::sim
