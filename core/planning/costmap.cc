#include "core/planning/costmap.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "common/error.h"

namespace strata::planning {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// 1D squared distance transform of f (Felzenszwalb & Huttenlocher 2012): d[q] = min_p (q-p)^2
// + f[p]. v, z are scratch buffers of size n and n + 1.
void Transform1D(const double* f, int n, double* d, int* v, double* z) {
  int k = 0;
  v[0] = 0;
  z[0] = -kInf;
  z[1] = kInf;
  for (int q = 1; q < n; ++q) {
    if (f[q] == kInf) continue;
    if (f[v[k]] == kInf) {  // only infinite parabolas so far: replace
      v[k] = q;
      continue;
    }
    double s;
    while (true) {
      const int p = v[k];
      s = ((f[q] + double(q) * q) - (f[p] + double(p) * p)) / (2.0 * (q - p));
      if (s <= z[k] && k > 0) {
        --k;
      } else {
        break;
      }
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = kInf;
  }
  if (f[v[0]] == kInf) {
    for (int q = 0; q < n; ++q) d[q] = kInf;
    return;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < q) ++k;
    const double dq = double(q) - v[k];
    d[q] = dq * dq + f[v[k]];
  }
}

// Squared distances in cells from every cell to the nearest source cell.
std::vector<double> SquaredCellDistances(const GridFrame& frame,
                                         const std::vector<uint8_t>& source) {
  const int w = frame.width, h = frame.height;
  std::vector<double> grid(frame.size());
  for (size_t i = 0; i < grid.size(); ++i) grid[i] = source[i] ? 0.0 : kInf;
  const int n = std::max(w, h);
  std::vector<double> f(n), d(n), z(n + 1);
  std::vector<int> v(n);
  for (int x = 0; x < w; ++x) {  // columns
    for (int y = 0; y < h; ++y) f[y] = grid[static_cast<size_t>(y) * w + x];
    Transform1D(f.data(), h, d.data(), v.data(), z.data());
    for (int y = 0; y < h; ++y) grid[static_cast<size_t>(y) * w + x] = d[y];
  }
  for (int y = 0; y < h; ++y) {  // rows
    double* row = grid.data() + static_cast<size_t>(y) * w;
    std::copy(row, row + w, f.begin());
    Transform1D(f.data(), w, d.data(), v.data(), z.data());
    std::copy(d.begin(), d.begin() + w, row);
  }
  return grid;
}

}  // namespace

Cell GridFrame::CellAt(const Eigen::Vector2d& p) const {
  const Eigen::Vector2d q = (p - origin_m) / resolution_m;
  return {static_cast<int>(std::floor(q.x())), static_cast<int>(std::floor(q.y()))};
}

double CostmapOptions::InscribedRadius(double resolution_m) const {
  const double padding =
      footprint_padding_m < 0.0 ? resolution_m * std::sqrt(2.0) : footprint_padding_m;
  return footprint_radius_m + padding;
}

uint8_t CostmapOptions::CostAtDistance(double d, double resolution_m) const {
  const double inscribed = InscribedRadius(resolution_m);
  if (d <= 0.0) return kCostLethal;
  if (d <= inscribed + 1e-9) return kCostInscribed;  // tolerance: 7 * 0.05 is 0.35000000000000003
  if (d <= inflation_radius_m + 1e-9) {
    return static_cast<uint8_t>(kCostMaxNonLethal *
                                std::exp(-cost_scaling_factor * (d - inscribed)));
  }
  return kCostFree;
}

std::vector<float> DistanceToSources(const GridFrame& frame, const std::vector<uint8_t>& source) {
  if (source.size() != frame.size()) throw Error("DistanceToSources: size does not match grid");
  const std::vector<double> sq = SquaredCellDistances(frame, source);
  std::vector<float> out(sq.size());
  for (size_t i = 0; i < sq.size(); ++i) {
    out[i] = static_cast<float>(std::sqrt(sq[i]) * frame.resolution_m);
  }
  return out;
}

Costmap BuildCostmap(const GridFrame& frame, const std::vector<int8_t>& occupancy,
                     const std::vector<Eigen::Vector3f>& obstacle_points,
                     const CostmapOptions& options, CostmapStats* stats) {
  if (frame.width <= 0 || frame.height <= 0 || !(frame.resolution_m > 0.0)) {
    throw Error("costmap: grid of " + std::to_string(frame.width) + "x" +
                std::to_string(frame.height) + " cells at " + std::to_string(frame.resolution_m) +
                " m: expected a positive size and resolution");
  }
  if (occupancy.size() != frame.size()) {
    throw Error("costmap: " + std::to_string(occupancy.size()) + " occupancy cells, expected " +
                std::to_string(frame.size()));
  }
  if (!(options.footprint_radius_m >= 0.0) ||
      !(options.inflation_radius_m >= options.footprint_radius_m) ||
      !(options.cost_scaling_factor > 0.0)) {
    throw Error(
        "costmap: expected footprint radius >= 0, inflation radius >= footprint radius and a "
        "positive cost scaling factor");
  }
  if (options.unknown == UnknownSpace::kUnknownCost &&
      (options.unknown_cost < 1 || options.unknown_cost > kCostMaxNonLethal)) {
    throw Error("costmap: unknown cost " + std::to_string(options.unknown_cost) +
                ", expected 1..252");
  }
  CostmapStats local;
  std::vector<uint8_t> lethal(frame.size(), 0);
  std::vector<uint8_t> unknown(frame.size(), 0);
  std::vector<uint8_t> obstacle(frame.size(), 0);
  for (size_t i = 0; i < occupancy.size(); ++i) {
    const int8_t v = occupancy[i];
    if (v < 0) {
      unknown[i] = 1;
      if (options.unknown == UnknownSpace::kLethal) lethal[i] = 1;
    } else if (v >= options.occupied_threshold) {
      lethal[i] = 1;
      obstacle[i] = 1;
    }
    local.grid_lethal_cells += lethal[i];
  }
  for (const Eigen::Vector3f& p : obstacle_points) {
    if (!(p.z() >= options.obstacle_min_z_m && p.z() <= options.obstacle_max_z_m)) continue;
    const Cell c = frame.CellAt(p.head<2>().cast<double>());
    if (!frame.Contains(c)) continue;
    ++local.cloud_points_in_band;
    uint8_t& l = lethal[frame.Index(c)];
    obstacle[frame.Index(c)] = 1;
    if (!l) {
      l = 1;
      ++local.cloud_lethal_cells;
    }
  }

  const std::vector<double> sq = SquaredCellDistances(frame, lethal);
  const double res = frame.resolution_m;
  Costmap costmap{frame, std::vector<uint8_t>(frame.size(), kCostFree), std::move(obstacle)};
  for (size_t i = 0; i < sq.size(); ++i) {
    uint8_t cost;
    if (sq[i] == 0.0) {
      cost = kCostLethal;
    } else {
      cost = options.CostAtDistance(std::sqrt(sq[i]) * res, res);
      local.inscribed_cells += cost == kCostInscribed;
    }
    if (unknown[i] && options.unknown == UnknownSpace::kUnknownCost && cost < kCostInscribed) {
      cost = std::max(cost, options.unknown_cost);
    }
    costmap.costs[i] = cost;
  }
  if (stats != nullptr) *stats = local;
  return costmap;
}

}  // namespace strata::planning
