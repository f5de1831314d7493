#include "stages/sim/truth.h"

#include <cmath>
#include <cstdio>
#include <string>

#include "common/file_io.h"

namespace strata::sim {
namespace fs = std::filesystem;

bool TruthGrid::CellOf(const Eigen::Vector2d& p, int* x, int* y) const {
  *x = static_cast<int>(std::floor((p.x() - origin_m.x()) / resolution_m));
  *y = static_cast<int>(std::floor((p.y() - origin_m.y()) / resolution_m));
  return *x >= 0 && *y >= 0 && *x < width && *y < height;
}

TruthGrid RasterizeGrid(const Scene& scene, double resolution_m, double z_lo, double z_hi,
                        const Eigen::Vector2d& start) {
  TruthGrid g;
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
  if (!g.CellOf(start, &sx, &sy) || g.at(sx, sy) == 100) return g;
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

void WriteGridFiles(const TruthGrid& g, const fs::path& pgm, const fs::path& yaml,
                    const std::string& comment) {
  std::string bytes = "P5\n# " + comment + "\n" + std::to_string(g.width) + " " +
                      std::to_string(g.height) + "\n255\n";
  const size_t header = bytes.size();
  bytes.resize(header + static_cast<size_t>(g.width) * g.height);
  for (int row = 0; row < g.height; ++row) {
    const int y = g.height - 1 - row;  // image top row = highest y
    for (int x = 0; x < g.width; ++x) {
      const int8_t c = g.at(x, y);
      bytes[header + static_cast<size_t>(row) * g.width + x] = static_cast<char>(c == 100 ? 0
                                                                                 : c == 0 ? 254
                                                                                          : 205);
    }
  }
  WriteFileAtomic(pgm, bytes);
  char text[512];
  std::snprintf(text, sizeof text,
                "# %s\nimage: %s\nmode: trinary\nresolution: %.6f\norigin: [%.6f, %.6f, 0.0]\n"
                "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
                comment.c_str(), pgm.filename().string().c_str(), g.resolution_m, g.origin_m.x(),
                g.origin_m.y());
  WriteFileAtomic(yaml, std::string(text));
}

void WriteTum(const fs::path& path, const std::vector<StampedPose>& poses,
              const std::string& comment) {
  WriteFileAtomic(path, [&](std::ostream& out) {
    out << "# " << comment << "\n# timestamp tx ty tz qx qy qz qw\n";
    char line[256];
    for (const StampedPose& p : poses) {
      const double h = 0.5 * p.pose.yaw;
      std::snprintf(line, sizeof line, "%.6f %.6f %.6f %.6f %.9f %.9f %.9f %.9f\n", p.stamp,
                    p.pose.x, p.pose.y, 0.0, 0.0, 0.0, std::sin(h), std::cos(h));
      out << line;
    }
  });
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
