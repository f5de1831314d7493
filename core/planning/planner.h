#pragma once
// Global path planning on a costmap (core/planning/costmap.h), as the paper does: Dijkstra on
// the 8-connected grid minimising the sum of step costs
//   step(a -> b) = |b - a| * (1 + cost_weight * cost(b) / 252)          (metres)
// over cells with cost <= max_cost (252: the footprint stays clear). A diagonal step needs both
// side cells traversable (no corner cutting). A* is an option: its heuristic, the octile
// distance, never exceeds the true cost (every step costs at least its length), so A* returns
// a path of the same, optimal cost.
//
// Then a shorter path through the same corridor: SmoothPath (greedy line-of-sight shortcutting,
// segments sampled every quarter cell) or ShortenPath (the taut string: shortcutting and corner
// cutting, segments checked by an exact cell traversal), so the footprint stays clear everywhere
// on the segments (with the costmap's padding, exactly).
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "core/planning/costmap.h"

namespace strata::planning {

struct PlannerOptions {
  bool astar = false;        // A* instead of Dijkstra (same optimal cost, fewer expansions)
  double cost_weight = 1.0;  // weight of the inflation cost in the step cost (0 = length only)
  uint8_t max_cost = kCostMaxNonLethal;  // cells above this cost are not entered
};

struct GridPath {
  std::vector<Cell> cells;  // start ... goal
  double cost = 0.0;        // sum of step costs (metres of weighted length)
  double length_m = 0.0;    // geometric length of the cell polyline
  size_t expanded = 0;      // cells taken from the queue (a measure of the work)
};

// True when the wheelchair centre may be in cell c.
inline bool Traversable(const Costmap& costmap, const Cell& c, uint8_t max_cost) {
  return costmap.frame.Contains(c) && costmap.at(c) <= max_cost;
}

// The optimal path from start to goal, or nullopt when the goal is not reachable. Throws Error
// when start or goal is outside the grid or not traversable.
std::optional<GridPath> PlanPath(const Costmap& costmap, const Cell& start, const Cell& goal,
                                 const PlannerOptions& options);

// 1 for every cell reachable from start under the same moves as PlanPath (flood fill).
std::vector<uint8_t> ReachableFrom(const Costmap& costmap, const Cell& start, uint8_t max_cost);

struct GoalSearchOptions {
  double max_distance_m = 2.0;      // how far from the target a goal cell may be (path distance)
  double slack_m = 0.35;            // accept a reachable cell up to this much farther than the
                                    // nearest traversable one (which may lie in a closed pocket)
  double max_object_depth_m = 1.0;  // how far the search may travel inside the target's own
                                    // obstacle before it reaches open space
};

struct GoalCell {
  Cell cell;
  double distance_m = 0.0;  // path distance from the target to the cell (see below)
};

// The goal cell for a target point (a marker, which may sit on its object): the nearest
// traversable cell by path distance from the target, where that path may leave the target's
// own obstacle (the obstacle cells it starts in, at most max_object_depth_m deep) but then may
// not enter any obstacle cell again, so it never crosses a wall. Unknown space is open space
// for this search (it is not an obstacle), so a marker in a closed, unmapped room stays in it.
// Among the traversable cells, the nearest reachable one (reachable[i]
// != 0) within `slack_m` of the nearest overall is taken; nullopt if there is none (a goal
// behind a closed wall). Throws Error if target is outside the grid.
std::optional<GoalCell> FindGoalCell(const Costmap& costmap, const Eigen::Vector2d& target,
                                     const std::vector<uint8_t>& reachable, uint8_t max_cost,
                                     const GoalSearchOptions& options);

// True if every point of segment a-b (sampled every quarter cell, ends included) is in a
// traversable cell.
bool SegmentClear(const Costmap& costmap, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                  uint8_t max_cost);

// The weighted cost of a polyline in the PlanPath metric, integrated by sampling each segment
// every quarter cell (the cost of the cell under each sample).
double PolylineCost(const Costmap& costmap, const std::vector<Eigen::Vector2d>& points,
                    const PlannerOptions& options);
double PolylineLength(const std::vector<Eigen::Vector2d>& points);

// True if every cell the segment a-b passes through is traversable: an exact cell traversal
// (where the segment runs exactly through a cell corner, every cell at that corner counts), so a
// part of a clear segment is clear too.
bool SegmentCellsClear(const Costmap& costmap, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                       uint8_t max_cost);

struct ShortenOptions {
  int max_rounds = 60;           // corner-cutting rounds (each followed by shortcutting)
  double min_gain_m = 1e-4;      // a corner is cut only if that shortens the path by this much
  size_t max_vertices = 100000;  // stop refining past this many vertices
};

// The shortest path near a planned one: the taut string through the same corridor. Starting from
// a grid path's cell centres (whose consecutive segments are legal moves, so they are kept as
// they are), it repeats (1) line-of-sight shortcutting, as SmoothPath, and (2) cutting each
// corner a-v-b by the segment p-q with p = v + t (a - v), q = v + t (b - v), the largest t of
// 1/2, 1/4, ..., 1/64 whose p-q is clear, until no corner shortens. Every new segment satisfies
// SegmentCellsClear(max_cost); the others are parts of the input's segments. So with max_cost
// below the planner's, the new segments keep a margin from obstacles that the planned path kept
// wherever it could. Deterministic; the first and last points are kept.
std::vector<Eigen::Vector2d> ShortenPath(const Costmap& costmap,
                                         const std::vector<Eigen::Vector2d>& points,
                                         uint8_t max_cost, const ShortenOptions& options = {});

// Cell centres of a grid path.
std::vector<Eigen::Vector2d> CellCenters(const GridFrame& frame, const std::vector<Cell>& cells);

// Greedy line-of-sight shortcutting: from each kept vertex, jump to the farthest later vertex
// whose segment is clear. The first and last points are kept. Every output segment satisfies
// SegmentClear.
std::vector<Eigen::Vector2d> SmoothPath(const Costmap& costmap,
                                        const std::vector<Eigen::Vector2d>& points,
                                        uint8_t max_cost);

}  // namespace strata::planning
