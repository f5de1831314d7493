#include "stages/loopclose/candidates.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <tuple>
#include <unordered_map>

namespace strata::loopclose {

namespace {

// A uniform grid over the plane holding submap indices by their centre.
class SpatialIndex {
 public:
  explicit SpatialIndex(double cell_m) : cell_m_(cell_m) {}
  void Insert(const Eigen::Vector2d& p, int value) {
    cells_[Key(Cell(p.x()), Cell(p.y()))].push_back(value);
  }
  // Values whose point may lie within `radius` of `p` (a superset; sorted, unique).
  std::vector<int> Near(const Eigen::Vector2d& p, double radius) const {
    std::vector<int> out;
    const int64_t x0 = Cell(p.x() - radius), x1 = Cell(p.x() + radius);
    const int64_t y0 = Cell(p.y() - radius), y1 = Cell(p.y() + radius);
    for (int64_t y = y0; y <= y1; ++y) {
      for (int64_t x = x0; x <= x1; ++x) {
        const auto it = cells_.find(Key(x, y));
        if (it != cells_.end()) out.insert(out.end(), it->second.begin(), it->second.end());
      }
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }

 private:
  int64_t Cell(double v) const { return static_cast<int64_t>(std::floor(v / cell_m_)); }
  static uint64_t Key(int64_t x, int64_t y) {
    return (static_cast<uint64_t>(x) << 32) ^ (static_cast<uint64_t>(y) & 0xffffffffu);
  }
  double cell_m_;
  std::unordered_map<uint64_t, std::vector<int>> cells_;
};

}  // namespace

std::string Fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
  return buf;
}

std::vector<Candidate> FindCandidates(const Keyframes& keyframes,
                                      const std::vector<Submap>& submaps, const LaserOptions& o,
                                      std::vector<size_t>* query_index) {
  const std::vector<const posegraph::Node*>& nodes = keyframes.nodes;
  const std::vector<double>& s = keyframes.s;
  const size_t n = nodes.size();
  std::vector<Candidate> candidates;
  SpatialIndex index(5.0);
  double max_extent = 0.0;
  for (size_t j = 0; j < submaps.size(); ++j) {
    index.Insert(submaps[j].center, static_cast<int>(j));
    max_extent = std::max(max_extent, submaps[j].extent_m);
  }
  const size_t stride = static_cast<size_t>(std::max(1, o.query_stride));
  for (size_t k = 0; k < n; k += stride) {
    const Eigen::Vector2d q = nodes[k]->pose2.translation();
    const std::vector<int> near = index.Near(q, o.max_radius_m + max_extent);
    std::vector<std::tuple<double, double, int>> chosen;  // (rank, distance, submap)
    for (int j : near) {
      const Submap& m = submaps[j];
      if (m.s_last > s[k] - o.min_travel_m) continue;  // earlier submaps only, far enough back
      const double travel = s[k] - m.s_anchor;
      const double radius = std::min(o.max_radius_m, o.base_radius_m + o.radius_per_m * travel);
      const double distance = (q - m.center).norm();
      if (distance > radius + m.extent_m) continue;
      // The part of the drift model's radius the capped search does not cover: beyond the caps
      // the true pose is often outside the window (a search that costs the most and fails most).
      const double uncovered =
          std::max(0.0, o.base_radius_m + o.radius_per_m * travel - o.max_radius_m);
      chosen.emplace_back(distance + o.uncovered_drift_weight * uncovered, distance, j);
    }
    // One visit of the place is a run of consecutive submaps: each visit within the radius keeps
    // its `submaps_per_visit` best ranked, so every pass the drift allows is searched (not only
    // the nearest few, which may all come from one pass) without searching one pass many times.
    if (o.submaps_per_visit > 0) {
      std::vector<std::tuple<double, double, int>> kept;
      for (size_t a = 0; a < chosen.size();) {  // `chosen` is in submap order (near is sorted)
        size_t b = a + 1;
        while (b < chosen.size() && std::get<2>(chosen[b]) == std::get<2>(chosen[b - 1]) + 1) ++b;
        std::sort(chosen.begin() + a, chosen.begin() + b);
        const size_t keep = std::min(b - a, static_cast<size_t>(o.submaps_per_visit));
        kept.insert(kept.end(), chosen.begin() + a, chosen.begin() + a + keep);
        a = b;
      }
      chosen = std::move(kept);
    }
    // The nearest submaps, those whose drift outgrows the caps ranked as if farther: ranking by
    // distance alone picks passes from anywhere in the log, whose windows, share of failed
    // searches and branch-and-bound cost per query grow with the length of the log.
    std::sort(chosen.begin(), chosen.end());
    if (o.max_candidates_per_query > 0 &&
        static_cast<int>(chosen.size()) > o.max_candidates_per_query) {
      chosen.resize(o.max_candidates_per_query);
    }
    std::sort(chosen.begin(), chosen.end(),
              [](const auto& a, const auto& b) { return std::get<2>(a) < std::get<2>(b); });
    for (const auto& [window, distance, j] : chosen) {
      const Submap& m = submaps[j];
      const double travel = s[k] - m.s_anchor;
      const double radius = std::min(o.max_radius_m, o.base_radius_m + o.radius_per_m * travel);
      Candidate c;
      c.query = nodes[k]->id;
      c.submap = j;
      c.anchor = nodes[m.anchor]->id;
      c.first = nodes[m.nodes.front()]->id;
      c.last = nodes[m.nodes.back()]->id;
      c.initial = Between(nodes[m.anchor]->pose2, nodes[k]->pose2);
      c.radius_m = radius;
      // Up to the full turn where the drift demands it (the window's headings then cover every
      // direction once).
      c.angle_rad =
          std::min({o.max_angle_rad, std::numbers::pi, o.base_angle_rad + o.angle_per_m * travel});
      candidates.push_back(c);
      query_index->push_back(k);
    }
  }
  return candidates;
}

}  // namespace strata::loopclose
