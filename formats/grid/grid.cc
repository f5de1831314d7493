#include "formats/grid/grid.h"

#include <cmath>

#include "common/error.h"

namespace strata::grid {
namespace fs = std::filesystem;

void CheckGeometry(const GridGeometry& g, const fs::path& name) {
  if (g.width <= 0 || g.height <= 0 || g.width > kMaxSide || g.height > kMaxSide ||
      int64_t{g.width} * g.height > kMaxCells) {
    throw ErrorInFile(name, "grid size " + std::to_string(g.width) + " x " +
                                std::to_string(g.height) + " is outside 1.." +
                                std::to_string(kMaxSide) + " per side");
  }
  if (!(g.resolution_m > 0.0) || !std::isfinite(g.resolution_m)) {
    throw ErrorInFile(name, "resolution must be a positive number of metres");
  }
  if (!g.origin_m.allFinite()) throw ErrorInFile(name, "origin must be finite");
}

}  // namespace strata::grid
