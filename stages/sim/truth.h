#pragma once
// Ground truth derived from the world: occupancy grids rasterised from the geometry, the true
// objects as semantic markers, and the room a point lies in.
#include <string>

#include <Eigen/Core>

#include "formats/grid/grid.h"
#include "formats/markers/markers.h"
#include "stages/sim/scene.h"
#include "stages/sim/world.h"

namespace strata::sim {

// Occupied (100): a cell any part of which (4 x 4 samples) lies inside a solid overlapping the
// height band [z_lo, z_hi]. Free (0): the other cells reachable from `start` (4-connected).
// Unknown (-1): the rest (outside the building, closed rooms). Row 0 is the lowest y.
grid::OccupancyGrid RasterizeGrid(const Scene& scene, double resolution_m, double z_lo, double z_hi,
                                  const Eigen::Vector2d& start);
// The cell holding a world point; false when outside the grid.
bool CellOf(const grid::OccupancyGrid& grid, const Eigen::Vector2d& p, int* x, int* y);

// The world's objects as markers at their true centroids, with their pixel in `grid`'s image
// (column, row from the top). Aliases equal to the name (any case) are left out.
markers::MarkerSet TrueMarkers(const World& world, const grid::OccupancyGrid& grid);

// The name of the room (World::rooms, first match) containing a point, or "".
std::string RoomAt(const World& world, const Eigen::Vector2d& p);

}  // namespace strata::sim
