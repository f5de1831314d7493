#include "core/planning/planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <string>
#include <utility>

#include "common/error.h"

namespace strata::planning {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kSqrt2 = 1.4142135623730951;
constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};

std::string CellText(const Cell& c) {
  return "(" + std::to_string(c.x) + ", " + std::to_string(c.y) + ")";
}

void CheckEndpoint(const Costmap& costmap, const Cell& c, uint8_t max_cost, const char* what) {
  if (!costmap.frame.Contains(c)) {
    throw Error(std::string("planner: ") + what + " cell " + CellText(c) + " is outside the " +
                std::to_string(costmap.frame.width) + "x" + std::to_string(costmap.frame.height) +
                " grid");
  }
  if (costmap.at(c) > max_cost) {
    throw Error(std::string("planner: ") + what + " cell " + CellText(c) + " has cost " +
                std::to_string(costmap.at(c)) + ", expected <= " + std::to_string(max_cost) +
                " (the footprint would touch an obstacle)");
  }
}

// Neighbour k of c is a legal move: inside, traversable, and for a diagonal both side cells
// traversable.
inline bool MoveAllowed(const Costmap& costmap, const Cell& c, int k, uint8_t max_cost) {
  const Cell n{c.x + kDx[k], c.y + kDy[k]};
  if (!Traversable(costmap, n, max_cost)) return false;
  if (k >= 4) {
    return Traversable(costmap, {c.x + kDx[k], c.y}, max_cost) &&
           Traversable(costmap, {c.x, c.y + kDy[k]}, max_cost);
  }
  return true;
}

struct QueueEntry {
  double key;
  uint32_t index;
  bool operator>(const QueueEntry& o) const {
    return key > o.key || (key == o.key && index > o.index);
  }
};
using MinQueue = std::priority_queue<QueueEntry, std::vector<QueueEntry>, std::greater<>>;

}  // namespace

std::optional<GridPath> PlanPath(const Costmap& costmap, const Cell& start, const Cell& goal,
                                 const PlannerOptions& options) {
  CheckEndpoint(costmap, start, options.max_cost, "start");
  CheckEndpoint(costmap, goal, options.max_cost, "goal");
  if (!(options.cost_weight >= 0.0)) throw Error("planner: cost weight must be >= 0");
  const GridFrame& frame = costmap.frame;
  const double res = frame.resolution_m;
  auto heuristic = [&](const Cell& c) {
    if (!options.astar) return 0.0;
    const int dx = std::abs(c.x - goal.x), dy = std::abs(c.y - goal.y);
    const int lo = std::min(dx, dy), hi = std::max(dx, dy);
    return res * ((hi - lo) + kSqrt2 * lo);
  };
  std::vector<double> g(frame.size(), kInf);
  std::vector<uint32_t> parent(frame.size(), std::numeric_limits<uint32_t>::max());
  std::vector<uint8_t> closed(frame.size(), 0);
  const uint32_t start_index = static_cast<uint32_t>(frame.Index(start));
  const uint32_t goal_index = static_cast<uint32_t>(frame.Index(goal));
  MinQueue queue;
  g[start_index] = 0.0;
  queue.push({heuristic(start), start_index});
  GridPath path;
  const double weight = options.cost_weight / kCostMaxNonLethal;
  while (!queue.empty()) {
    const QueueEntry top = queue.top();
    queue.pop();
    if (closed[top.index]) continue;
    closed[top.index] = 1;
    ++path.expanded;
    if (top.index == goal_index) break;
    const Cell c = frame.CellOfIndex(top.index);
    for (int k = 0; k < 8; ++k) {
      if (!MoveAllowed(costmap, c, k, options.max_cost)) continue;
      const Cell n{c.x + kDx[k], c.y + kDy[k]};
      const uint32_t ni = static_cast<uint32_t>(frame.Index(n));
      if (closed[ni]) continue;
      const double step = (k < 4 ? res : kSqrt2 * res) * (1.0 + weight * costmap.costs[ni]);
      const double candidate = g[top.index] + step;
      if (candidate < g[ni]) {
        g[ni] = candidate;
        parent[ni] = top.index;
        queue.push({candidate + heuristic(n), ni});
      }
    }
  }
  if (!closed[goal_index]) return std::nullopt;
  for (uint32_t i = goal_index;; i = parent[i]) {
    path.cells.push_back(frame.CellOfIndex(i));
    if (i == start_index) break;
  }
  std::reverse(path.cells.begin(), path.cells.end());
  path.cost = g[goal_index];
  for (size_t i = 1; i < path.cells.size(); ++i) {
    const bool diagonal =
        path.cells[i].x != path.cells[i - 1].x && path.cells[i].y != path.cells[i - 1].y;
    path.length_m += diagonal ? kSqrt2 * res : res;
  }
  return path;
}

std::vector<uint8_t> ReachableFrom(const Costmap& costmap, const Cell& start, uint8_t max_cost) {
  const GridFrame& frame = costmap.frame;
  std::vector<uint8_t> reached(frame.size(), 0);
  if (!Traversable(costmap, start, max_cost)) return reached;
  std::vector<uint32_t> stack{static_cast<uint32_t>(frame.Index(start))};
  reached[stack.back()] = 1;
  while (!stack.empty()) {
    const Cell c = frame.CellOfIndex(stack.back());
    stack.pop_back();
    for (int k = 0; k < 8; ++k) {
      if (!MoveAllowed(costmap, c, k, max_cost)) continue;
      const uint32_t ni = static_cast<uint32_t>(frame.Index({c.x + kDx[k], c.y + kDy[k]}));
      if (!reached[ni]) {
        reached[ni] = 1;
        stack.push_back(ni);
      }
    }
  }
  return reached;
}

std::optional<GoalCell> FindGoalCell(const Costmap& costmap, const Eigen::Vector2d& target,
                                     const std::vector<uint8_t>& reachable, uint8_t max_cost,
                                     const GoalSearchOptions& options) {
  const GridFrame& frame = costmap.frame;
  const Cell t = frame.CellAt(target);
  if (!frame.Contains(t)) {
    throw Error("planner: target (" + std::to_string(target.x()) + ", " +
                std::to_string(target.y()) + ") is outside the grid");
  }
  if (reachable.size() != frame.size() ||
      (!costmap.obstacle.empty() && costmap.obstacle.size() != frame.size())) {
    throw Error("planner: reachable or obstacle mask of the wrong size");
  }
  // A window around the target bounds the search.
  const double res = frame.resolution_m;
  const int r = static_cast<int>(std::ceil(options.max_distance_m / res)) + 1;
  const int x0 = std::max(0, t.x - r), x1 = std::min(frame.width - 1, t.x + r);
  const int y0 = std::max(0, t.y - r), y1 = std::min(frame.height - 1, t.y + r);
  const int w = x1 - x0 + 1, h = y1 - y0 + 1;
  auto local = [&](const Cell& c) { return static_cast<uint32_t>((c.y - y0) * w + (c.x - x0)); };
  auto lethal = [&](const Cell& c) {
    return costmap.obstacle.empty() ? costmap.at(c) == kCostLethal
                                    : costmap.obstacle[frame.Index(c)] != 0;
  };
  // State = local index * 2 + phase; phase 0: still inside the target's own obstacle.
  std::vector<double> dist(static_cast<size_t>(w) * h * 2, kInf);
  std::vector<uint8_t> done(dist.size(), 0);
  MinQueue queue;
  const uint32_t s0 = local(t) * 2 + (lethal(t) ? 0 : 1);
  dist[s0] = 0.0;
  queue.push({0.0, s0});
  double best_any = kInf;
  std::optional<GoalCell> best;
  while (!queue.empty()) {
    const QueueEntry top = queue.top();
    queue.pop();
    if (done[top.index]) continue;
    done[top.index] = 1;
    const double d = top.key;
    if (d > options.max_distance_m || d > best_any + options.slack_m) break;
    const int phase = static_cast<int>(top.index & 1u);
    const uint32_t li = top.index >> 1;
    const Cell c{x0 + static_cast<int>(li % w), y0 + static_cast<int>(li / w)};
    if (phase == 1 && costmap.at(c) <= max_cost) {
      best_any = std::min(best_any, d);
      if (reachable[frame.Index(c)] &&
          (!best || d < best->distance_m ||
           (d == best->distance_m && frame.Index(c) < frame.Index(best->cell)))) {
        best = GoalCell{c, d};
      }
    }
    for (int k = 0; k < 8; ++k) {
      const Cell n{c.x + kDx[k], c.y + kDy[k]};
      if (n.x < x0 || n.x > x1 || n.y < y0 || n.y > y1) continue;
      int next_phase;
      if (phase == 0) {
        next_phase = lethal(n) ? 0 : 1;
        if (next_phase == 0 && d >= options.max_object_depth_m) continue;
      } else {
        if (lethal(n)) continue;
        if (k >= 4 && (lethal({n.x, c.y}) || lethal({c.x, n.y}))) continue;
        next_phase = 1;
      }
      const uint32_t ns = local(n) * 2 + static_cast<uint32_t>(next_phase);
      const double nd = d + (k < 4 ? res : kSqrt2 * res);
      if (nd < dist[ns]) {
        dist[ns] = nd;
        queue.push({nd, ns});
      }
    }
  }
  return best;
}

bool SegmentClear(const Costmap& costmap, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                  uint8_t max_cost) {
  const double step = 0.25 * costmap.frame.resolution_m;
  const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / step)));
  for (int i = 0; i <= n; ++i) {
    const Eigen::Vector2d p = a + (b - a) * (static_cast<double>(i) / n);
    if (!Traversable(costmap, costmap.frame.CellAt(p), max_cost)) return false;
  }
  return true;
}

double PolylineCost(const Costmap& costmap, const std::vector<Eigen::Vector2d>& points,
                    const PlannerOptions& options) {
  const double step = 0.25 * costmap.frame.resolution_m;
  const double weight = options.cost_weight / kCostMaxNonLethal;
  double total = 0.0;
  for (size_t s = 1; s < points.size(); ++s) {
    const Eigen::Vector2d a = points[s - 1], b = points[s];
    const double length = (b - a).norm();
    const int n = std::max(1, static_cast<int>(std::ceil(length / step)));
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector2d p = a + (b - a) * ((i + 0.5) / n);
      const Cell c = costmap.frame.CellAt(p);
      const double cost = costmap.frame.Contains(c) ? costmap.at(c) : kCostLethal;
      total += (length / n) * (1.0 + weight * cost);
    }
  }
  return total;
}

double PolylineLength(const std::vector<Eigen::Vector2d>& points) {
  double total = 0.0;
  for (size_t i = 1; i < points.size(); ++i) total += (points[i] - points[i - 1]).norm();
  return total;
}

std::vector<Eigen::Vector2d> CellCenters(const GridFrame& frame, const std::vector<Cell>& cells) {
  std::vector<Eigen::Vector2d> out;
  out.reserve(cells.size());
  for (const Cell& c : cells) out.push_back(frame.Center(c));
  return out;
}

bool SegmentCellsClear(const Costmap& costmap, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                       uint8_t max_cost) {
  const GridFrame& f = costmap.frame;
  const Eigen::Vector2d u0 = (a - f.origin_m) / f.resolution_m;
  const Eigen::Vector2d u1 = (b - f.origin_m) / f.resolution_m;
  int cx = static_cast<int>(std::floor(u0.x())), cy = static_cast<int>(std::floor(u0.y()));
  const int ex = static_cast<int>(std::floor(u1.x())), ey = static_cast<int>(std::floor(u1.y()));
  auto clear = [&](int x, int y) { return Traversable(costmap, {x, y}, max_cost); };
  if (!clear(cx, cy)) return false;
  const double dx = u1.x() - u0.x(), dy = u1.y() - u0.y();
  const int sx = dx > 0 ? 1 : (dx < 0 ? -1 : 0), sy = dy > 0 ? 1 : (dy < 0 ? -1 : 0);
  // Parameter t (0..1 along the segment) of the next vertical / horizontal cell boundary.
  double tx = sx == 0 ? kInf : (sx > 0 ? cx + 1 - u0.x() : u0.x() - cx) / std::abs(dx);
  double ty = sy == 0 ? kInf : (sy > 0 ? cy + 1 - u0.y() : u0.y() - cy) / std::abs(dy);
  const double step_x = sx == 0 ? kInf : 1.0 / std::abs(dx);
  const double step_y = sy == 0 ? kInf : 1.0 / std::abs(dy);
  const int steps = std::abs(ex - cx) + std::abs(ey - cy);
  for (int i = 0; i < steps && (cx != ex || cy != ey); ++i) {
    if (std::abs(tx - ty) <= 1e-12) {  // through a corner: both side cells and the diagonal one
      if (!clear(cx + sx, cy) || !clear(cx, cy + sy)) return false;
      cx += sx;
      cy += sy;
      tx += step_x;
      ty += step_y;
      ++i;
    } else if (tx < ty) {
      cx += sx;
      tx += step_x;
    } else {
      cy += sy;
      ty += step_y;
    }
    if (!clear(cx, cy)) return false;
  }
  return true;
}

namespace {

// Line-of-sight shortcutting on a polyline whose consecutive segments are legal: from each kept
// vertex, jump to the farthest later vertex before the first one it cannot see.
template <typename Clear>
std::vector<Eigen::Vector2d> Shortcut(const std::vector<Eigen::Vector2d>& p, const Clear& clear) {
  if (p.size() <= 2) return p;
  std::vector<Eigen::Vector2d> out{p.front()};
  size_t i = 0;
  while (i + 1 < p.size()) {
    size_t best = i + 1;
    for (size_t j = i + 2; j < p.size(); ++j) {
      if (!clear(p[i], p[j])) break;
      best = j;
    }
    out.push_back(p[best]);
    i = best;
  }
  return out;
}

}  // namespace

std::vector<Eigen::Vector2d> ShortenPath(const Costmap& costmap,
                                         const std::vector<Eigen::Vector2d>& points,
                                         uint8_t max_cost, const ShortenOptions& options) {
  // A new segment may cross cells up to max_cost, or up to the cost of its own ends' cells where
  // those are higher (a start beside a wall), never above the planner's limit.
  auto cost_at = [&](const Eigen::Vector2d& p) {
    const Cell c = costmap.frame.CellAt(p);
    return costmap.frame.Contains(c) ? costmap.at(c) : kCostLethal;
  };
  auto clear = [&](const Eigen::Vector2d& p, const Eigen::Vector2d& q) {
    const uint8_t limit =
        std::min<uint8_t>(kCostMaxNonLethal, std::max({max_cost, cost_at(p), cost_at(q)}));
    return SegmentCellsClear(costmap, p, q, limit);
  };
  std::vector<Eigen::Vector2d> path = Shortcut(points, clear);
  for (int round = 0; round < options.max_rounds && path.size() > 2; ++round) {
    std::vector<Eigen::Vector2d> cut{path.front()};
    bool changed = false;
    for (size_t i = 1; i + 1 < path.size(); ++i) {
      const Eigen::Vector2d a = cut.back(), v = path[i], b = path[i + 1];
      const double before = (v - a).norm() + (b - v).norm();
      bool done = false;
      for (double t = 0.5; t >= 1.0 / 64 && !done; t *= 0.5) {
        const Eigen::Vector2d p = v + t * (a - v), q = v + t * (b - v);
        const double gain = t * before - (q - p).norm();
        if (gain < options.min_gain_m) break;  // smaller t gains less
        if (clear(p, q)) {
          cut.push_back(p);
          cut.push_back(q);
          done = changed = true;
        }
      }
      if (!done) cut.push_back(v);
    }
    cut.push_back(path.back());
    path = Shortcut(cut, clear);
    if (!changed || path.size() > options.max_vertices) break;
  }
  return path;
}

std::vector<Eigen::Vector2d> SmoothPath(const Costmap& costmap,
                                        const std::vector<Eigen::Vector2d>& points,
                                        uint8_t max_cost) {
  if (points.size() <= 2) return points;
  std::vector<Eigen::Vector2d> out{points.front()};
  size_t i = 0;
  while (i + 1 < points.size()) {
    size_t best = i + 1;  // consecutive cell centres of a planned path are always clear
    for (size_t j = i + 2; j < points.size(); ++j) {
      if (!SegmentClear(costmap, points[i], points[j], max_cost)) break;
      best = j;
    }
    out.push_back(points[best]);
    i = best;
  }
  return out;
}

}  // namespace strata::planning
