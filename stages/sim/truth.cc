#include "stages/sim/truth.h"

#include <cmath>
#include <string>
#include <vector>

namespace strata::sim {
namespace fs = std::filesystem;

bool CellOf(const grid::OccupancyGrid& g, const Eigen::Vector2d& p, int* x, int* y) {
  *x = static_cast<int>(std::floor((p.x() - g.origin_m.x()) / g.resolution_m));
  *y = static_cast<int>(std::floor((p.y() - g.origin_m.y()) / g.resolution_m));
  return *x >= 0 && *y >= 0 && *x < g.width && *y < g.height;
}

grid::OccupancyGrid RasterizeGrid(const Scene& scene, double resolution_m, double z_lo, double z_hi,
                                  const Eigen::Vector2d& start) {
  grid::OccupancyGrid g;
  g.resolution_m = resolution_m;
  g.origin_m = (scene.min_corner() / resolution_m).array().floor().matrix() * resolution_m;
  g.width = static_cast<int>(std::ceil((scene.max_corner().x() - g.origin_m.x()) / resolution_m));
  g.height = static_cast<int>(std::ceil((scene.max_corner().y() - g.origin_m.y()) / resolution_m));
  g.cells.assign(static_cast<size_t>(g.width) * g.height, -1);
  constexpr int kSamples = 4;
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      bool occupied = false;
      for (int i = 0; i < kSamples && !occupied; ++i) {
        for (int j = 0; j < kSamples && !occupied; ++j) {
          const double px = g.origin_m.x() + (x + (i + 0.5) / kSamples) * resolution_m;
          const double py = g.origin_m.y() + (y + (j + 0.5) / kSamples) * resolution_m;
          occupied = scene.Occupied(px, py, z_lo, z_hi);
        }
      }
      if (occupied) g.cells[static_cast<size_t>(y) * g.width + x] = 100;
    }
  }
  int sx, sy;
  if (!CellOf(g, start, &sx, &sy) || g.at(sx, sy) == 100) return g;
  std::vector<std::pair<int, int>> stack = {{sx, sy}};
  g.cells[static_cast<size_t>(sy) * g.width + sx] = 0;
  while (!stack.empty()) {
    const auto [x, y] = stack.back();
    stack.pop_back();
    const int nbr[4][2] = {{x + 1, y}, {x - 1, y}, {x, y + 1}, {x, y - 1}};
    for (const auto& n : nbr) {
      if (n[0] < 0 || n[1] < 0 || n[0] >= g.width || n[1] >= g.height) continue;
      int8_t& c = g.cells[static_cast<size_t>(n[1]) * g.width + n[0]];
      if (c != -1) continue;
      c = 0;
      stack.push_back({n[0], n[1]});
    }
  }
  return g;
}

markers::MarkerSet TrueMarkers(const World& world, const grid::OccupancyGrid& grid) {
  markers::MarkerSet set;
  set.frame = "map";
  auto lower = [](std::string s) {
    for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
  };
  for (const Object& o : world.objects) {
    markers::Marker m;
    m.name = o.name;
    m.position = o.Centroid();
    for (const std::string& a : o.aliases) {
      if (lower(a) != lower(o.name)) m.aliases.push_back(a);
    }
    int x, y;
    if (CellOf(grid, o.center, &x, &y)) m.grid_pixel = Eigen::Vector2i(x, grid.height - 1 - y);
    set.markers.push_back(std::move(m));
  }
  return set;
}

std::string RoomAt(const World& world, const Eigen::Vector2d& p) {
  for (const Room& room : world.rooms) {
    bool inside = false;
    const auto& poly = room.polygon;
    for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
      if ((poly[i].y() > p.y()) != (poly[j].y() > p.y()) &&
          p.x() <
              (poly[j].x() - poly[i].x()) * (p.y() - poly[i].y()) / (poly[j].y() - poly[i].y()) +
                  poly[i].x()) {
        inside = !inside;
      }
    }
    if (inside) return room.name;
  }
  return "";
}

}  // namespace strata::sim
