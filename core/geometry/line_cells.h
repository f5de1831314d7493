#pragma once
// The grid cells a straight beam crosses: Bresenham's line, 8-connected, from the start cell to
// the end cell, both included, in order. The rasterizer's ray casting and its benchmark walk it.
#include <cstdlib>

namespace strata::geometry {

// Calls visit(x, y) for each cell of the line from (x0, y0) to (x1, y1).
template <typename Visit>
void ForEachLineCell(int x0, int y0, int x1, int y1, Visit&& visit) {
  int x = x0, y = y0;
  const int dx = std::abs(x1 - x), dy = -std::abs(y1 - y);
  const int sx = x < x1 ? 1 : -1, sy = y < y1 ? 1 : -1;
  int err = dx + dy;
  while (true) {
    visit(x, y);
    if (x == x1 && y == y1) return;
    const int e2 = 2 * err;
    if (e2 >= dy) {
      err += dy;
      x += sx;
    }
    if (e2 <= dx) {
      err += dx;
      y += sy;
    }
  }
}

}  // namespace strata::geometry
