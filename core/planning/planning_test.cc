#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "common/error.h"
#include "core/planning/costmap.h"
#include "core/planning/planner.h"

namespace strata::planning {
namespace {

constexpr double kSqrt2 = 1.4142135623730951;

GridFrame Frame(int w, int h, double res = 0.05) { return {res, Eigen::Vector2d(0, 0), w, h}; }

// A costmap with chosen raw costs (no inflation), for planner tests.
Costmap RawCostmap(int w, int h, uint8_t fill = kCostFree) {
  return {Frame(w, h, 1.0), std::vector<uint8_t>(static_cast<size_t>(w) * h, fill), {}};
}

void SetCost(Costmap& m, int x, int y, uint8_t c) { m.costs[m.frame.Index({x, y})] = c; }

TEST(DistanceToSources, MatchesBruteForce) {
  std::mt19937 rng(7);
  const GridFrame frame = Frame(37, 23, 0.1);
  std::vector<uint8_t> src(frame.size(), 0);
  for (auto& s : src) s = (rng() % 40 == 0);
  const std::vector<float> d = DistanceToSources(frame, src);
  for (int y = 0; y < frame.height; ++y) {
    for (int x = 0; x < frame.width; ++x) {
      double best = std::numeric_limits<double>::infinity();
      for (int yy = 0; yy < frame.height; ++yy) {
        for (int xx = 0; xx < frame.width; ++xx) {
          if (src[frame.Index({xx, yy})]) best = std::min(best, std::hypot(xx - x, yy - y) * 0.1);
        }
      }
      ASSERT_NEAR(d[frame.Index({x, y})], best, 1e-5) << x << "," << y;
    }
  }
}

TEST(Costmap, InflationFollowsNav2Decay) {
  const GridFrame frame = Frame(61, 61, 0.05);
  std::vector<int8_t> occ(frame.size(), 0);
  occ[frame.Index({30, 30})] = 100;
  CostmapOptions o;
  o.footprint_radius_m = 0.35;
  o.footprint_padding_m = 0.0;
  o.inflation_radius_m = 1.0;
  o.cost_scaling_factor = 3.0;
  CostmapStats stats;
  const Costmap m = BuildCostmap(frame, occ, {}, o, &stats);
  EXPECT_EQ(m.at({30, 30}), kCostLethal);
  EXPECT_EQ(m.at({37, 30}), kCostInscribed);  // 0.35 m: on the inscribed radius
  EXPECT_EQ(m.at({38, 30}), static_cast<uint8_t>(252 * std::exp(-3.0 * (0.40 - 0.35))));
  EXPECT_EQ(m.at({38, 30}), 216);  // 252 exp(-0.15) = 216.9
  EXPECT_EQ(m.at({50, 30}), static_cast<uint8_t>(252 * std::exp(-3.0 * (1.0 - 0.35))));
  EXPECT_EQ(m.at({51, 30}), kCostFree);  // 1.05 m: beyond the inflation radius
  EXPECT_EQ(m.at({35, 35}), 249);        // 0.3536 m: just outside the inscribed radius
  EXPECT_EQ(stats.grid_lethal_cells, 1u);
  // The default padding (one cell diagonal) widens the inscribed band.
  o.footprint_padding_m = -1.0;
  const Costmap padded = BuildCostmap(frame, occ, {}, o);
  EXPECT_EQ(padded.at({38, 30}), kCostInscribed);  // 0.40 <= 0.35 + 0.0707
  EXPECT_LT(padded.at({39, 30}), kCostInscribed);  // 0.45 > 0.4207
}

TEST(Costmap, CloudObstaclesInHeightBandAreLethal) {
  const GridFrame frame = Frame(40, 40, 0.05);
  std::vector<int8_t> occ(frame.size(), 0);
  CostmapOptions o;
  const std::vector<Eigen::Vector3f> points = {
      {0.52f, 0.52f, 0.75f},  // table top: in the band
      {1.02f, 1.02f, 0.01f},  // floor: below the band
      {1.52f, 0.22f, 1.80f},  // above the band (ceiling lamp)
      {9.0f, 9.0f, 0.5f},     // outside the grid
  };
  CostmapStats stats;
  const Costmap m = BuildCostmap(frame, occ, points, o, &stats);
  EXPECT_EQ(m.at({10, 10}), kCostLethal);
  EXPECT_NE(m.at({20, 20}), kCostLethal);
  EXPECT_NE(m.at({30, 4}), kCostLethal);
  EXPECT_EQ(stats.cloud_points_in_band, 1u);
  EXPECT_EQ(stats.cloud_lethal_cells, 1u);
}

TEST(Costmap, UnknownSpacePolicies) {
  const GridFrame frame = Frame(50, 10, 0.05);
  std::vector<int8_t> occ(frame.size(), 0);
  for (int y = 0; y < 10; ++y) occ[frame.Index({25, y})] = -1;
  CostmapOptions o;
  o.unknown = UnknownSpace::kLethal;
  EXPECT_EQ(BuildCostmap(frame, occ, {}, o).at({25, 5}), kCostLethal);
  EXPECT_EQ(BuildCostmap(frame, occ, {}, o).at({20, 5}), kCostInscribed);
  o.unknown = UnknownSpace::kFree;
  EXPECT_EQ(BuildCostmap(frame, occ, {}, o).at({25, 5}), kCostFree);
  o.unknown = UnknownSpace::kUnknownCost;
  o.unknown_cost = 100;
  EXPECT_EQ(BuildCostmap(frame, occ, {}, o).at({25, 5}), 100);
  EXPECT_EQ(BuildCostmap(frame, occ, {}, o).at({20, 5}), kCostFree);
  o.unknown_cost = 0;
  EXPECT_THROW(BuildCostmap(frame, occ, {}, o), Error);
  EXPECT_THROW(BuildCostmap(frame, std::vector<int8_t>(3, 0), {}, CostmapOptions{}), Error);
}

TEST(PlanPath, UnknownSpaceLethalBlocksCostedIsCrossedAtItsCost) {
  // A 3 m wide band of unknown cells across a 6 m wide map separates start and goal.
  const GridFrame frame = Frame(40, 120, 0.05);
  std::vector<int8_t> occ(frame.size(), 0);
  for (int y = 40; y < 80; ++y) {
    for (int x = 0; x < 40; ++x) occ[frame.Index({x, y})] = -1;
  }
  CostmapOptions co;
  co.unknown = UnknownSpace::kLethal;
  PlannerOptions o;
  o.cost_weight = 1.0;
  EXPECT_FALSE(PlanPath(BuildCostmap(frame, occ, {}, co), {20, 10}, {20, 110}, o));
  co.unknown = UnknownSpace::kUnknownCost;
  co.unknown_cost = 126;  // each step in the band costs 1.5 times its length
  const auto p = PlanPath(BuildCostmap(frame, occ, {}, co), {20, 10}, {20, 110}, o);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->cost, 0.05 * (60 + 40 * 1.5), 1e-9);  // 100 straight steps, 40 of them costed
  co.unknown = UnknownSpace::kFree;
  const auto f = PlanPath(BuildCostmap(frame, occ, {}, co), {20, 10}, {20, 110}, o);
  ASSERT_TRUE(f);
  EXPECT_NEAR(f->cost, 0.05 * 100, 1e-9);
}

TEST(PlanPath, StraightAndDiagonalOptimalCosts) {
  Costmap m = RawCostmap(10, 10);
  PlannerOptions o;
  o.cost_weight = 0.0;
  auto p = PlanPath(m, {0, 0}, {9, 0}, o);
  ASSERT_TRUE(p);
  EXPECT_DOUBLE_EQ(p->cost, 9.0);
  EXPECT_EQ(p->cells.size(), 10u);
  p = PlanPath(m, {0, 0}, {5, 5}, o);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->cost, 5 * kSqrt2, 1e-12);
  p = PlanPath(m, {0, 0}, {7, 3}, o);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->cost, 4 + 3 * kSqrt2, 1e-12);
  EXPECT_NEAR(p->length_m, 4 + 3 * kSqrt2, 1e-12);
}

TEST(PlanPath, DetourAroundWallAndNoCornerCutting) {
  // A wall at x = 5 from y = 0 to y = 7; start (0,0), goal (9,0): the path must go over y = 8.
  Costmap m = RawCostmap(10, 10);
  for (int y = 0; y <= 7; ++y) SetCost(m, 5, y, kCostLethal);
  PlannerOptions o;
  o.cost_weight = 0.0;
  const auto p = PlanPath(m, {0, 0}, {9, 0}, o);
  ASSERT_TRUE(p);
  // Up to (4,7) diagonally+straight: 4 diag + 3 up; (4,7)->(4,8)?? no corner cutting past
  // (5,7): (4,7)->(5,8) is diagonal with side cell (5,7) lethal, so forbidden. Optimal:
  // (0,0)->(4,4) 4 diag, up to (4,7) 3, (4,8) 1, (5,8) 1, (6,7)? side (5,7) lethal -> (6,8) 1,
  // then down (6,8)->(9,5) 3 diag, (9,5)->(9,0) 5. Total 4d + 3 + 1 + 1 + 1 + 3d + 5 = 11+7d.
  EXPECT_NEAR(p->cost, 11 + 7 * kSqrt2, 1e-12);
  for (const Cell& c : p->cells) EXPECT_NE(m.at(c), kCostLethal);
}

TEST(PlanPath, CostWeightPrefersLowCostCells) {
  // Row y = 1 is costly, row y = 0 is free and longer only by the ends.
  Costmap m = RawCostmap(12, 3);
  for (int x = 1; x < 11; ++x) SetCost(m, x, 1, 252);
  PlannerOptions o;
  o.cost_weight = 0.0;
  auto p = PlanPath(m, {0, 1}, {11, 1}, o);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->cost, 11.0, 1e-12);
  o.cost_weight = 1.0;  // each step on y = 1 costs twice its length
  p = PlanPath(m, {0, 1}, {11, 1}, o);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->cost, 9 + 2 * kSqrt2, 1e-12);  // down, along y = 0, up
  for (size_t i = 1; i + 1 < p->cells.size(); ++i) EXPECT_NE(p->cells[i].y, 1);
}

// Bellman-Ford over the same move set: an independent check of Dijkstra's optimality.
double BellmanFord(const Costmap& m, const Cell& s, const Cell& g, double weight) {
  const GridFrame& f = m.frame;
  std::vector<double> d(f.size(), std::numeric_limits<double>::infinity());
  d[f.Index(s)] = 0;
  auto ok = [&](int x, int y) { return Traversable(m, {x, y}, kCostMaxNonLethal); };
  for (bool changed = true; changed;) {
    changed = false;
    for (int y = 0; y < f.height; ++y) {
      for (int x = 0; x < f.width; ++x) {
        if (!ok(x, y) || std::isinf(d[f.Index({x, y})])) continue;
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            if ((dx == 0 && dy == 0) || !ok(x + dx, y + dy)) continue;
            if (dx != 0 && dy != 0 && (!ok(x + dx, y) || !ok(x, y + dy))) continue;
            const size_t n = f.Index({x + dx, y + dy});
            const double step = (dx && dy ? kSqrt2 : 1.0) * f.resolution_m *
                                (1 + weight / kCostMaxNonLethal * m.costs[n]);
            if (d[f.Index({x, y})] + step < d[n] - 1e-12) {
              d[n] = d[f.Index({x, y})] + step;
              changed = true;
            }
          }
        }
      }
    }
  }
  return d[f.Index(g)];
}

TEST(PlanPath, DijkstraEqualsAStarEqualsBellmanFordOnRandomGrids) {
  std::mt19937 rng(42);
  for (int trial = 0; trial < 20; ++trial) {
    Costmap m = RawCostmap(30, 25);
    for (auto& c : m.costs) {
      const unsigned r = rng() % 100;
      c = r < 22 ? kCostLethal : static_cast<uint8_t>(rng() % 253);
    }
    const Cell s{0, 0}, g{29, 24};
    SetCost(m, s.x, s.y, 0);
    SetCost(m, g.x, g.y, 0);
    PlannerOptions o;
    o.cost_weight = 2.0;
    const auto dijkstra = PlanPath(m, s, g, o);
    o.astar = true;
    const auto astar = PlanPath(m, s, g, o);
    const double reference = BellmanFord(m, s, g, 2.0);
    ASSERT_EQ(dijkstra.has_value(), !std::isinf(reference)) << trial;
    ASSERT_EQ(astar.has_value(), dijkstra.has_value()) << trial;
    if (!dijkstra) continue;
    EXPECT_NEAR(dijkstra->cost, reference, 1e-9) << trial;
    EXPECT_NEAR(astar->cost, reference, 1e-9) << trial;
    EXPECT_LE(astar->expanded, dijkstra->expanded);
  }
}

TEST(PlanPath, ClosedWallIsUnreachable) {
  Costmap m = RawCostmap(20, 20);
  for (int i = 5; i <= 15; ++i) {  // a closed box around (10,10)
    SetCost(m, i, 5, kCostLethal);
    SetCost(m, i, 15, kCostLethal);
    SetCost(m, 5, i, kCostLethal);
    SetCost(m, 15, i, kCostLethal);
  }
  EXPECT_FALSE(PlanPath(m, {0, 0}, {10, 10}, PlannerOptions{}));
  PlannerOptions astar;
  astar.astar = true;
  EXPECT_FALSE(PlanPath(m, {0, 0}, {10, 10}, astar));
  const auto reach = ReachableFrom(m, {0, 0}, kCostMaxNonLethal);
  EXPECT_FALSE(reach[m.frame.Index({10, 10})]);
  EXPECT_TRUE(reach[m.frame.Index({19, 19})]);
  // A diagonal gap is not a door: (5,5) removed leaves the box closed for 8-connected moves
  // that may not cut corners.
  SetCost(m, 5, 5, 0);
  EXPECT_FALSE(PlanPath(m, {0, 0}, {10, 10}, PlannerOptions{}));
  // Endpoints on obstacles are errors, not "unreachable".
  EXPECT_THROW(PlanPath(m, {0, 0}, {5, 6}, PlannerOptions{}), Error);
  EXPECT_THROW(PlanPath(m, {0, 0}, {25, 6}, PlannerOptions{}), Error);
}

TEST(FindGoalCell, NearestFreeCellBesideObjectAndNeverThroughWalls) {
  // 0.1 m cells. A table (lethal block) at x 4..6, y 4..6; a wall at x = 12 closing the room
  // x > 12 on the right.
  Costmap m = RawCostmap(20, 12);
  m.frame.resolution_m = 0.1;
  for (int y = 4; y <= 6; ++y) {
    for (int x = 4; x <= 6; ++x) SetCost(m, x, y, kCostLethal);
  }
  for (int y = 0; y < 12; ++y) SetCost(m, 12, y, kCostLethal);
  const auto reach = ReachableFrom(m, {0, 0}, kCostMaxNonLethal);
  GoalSearchOptions o;
  o.max_distance_m = 1.0;
  // Marker at the table centre: the goal is just beside the table, 0.2 m of path away.
  auto goal = FindGoalCell(m, {0.55, 0.55}, reach, kCostMaxNonLethal, o);
  ASSERT_TRUE(goal);
  EXPECT_NEAR(goal->distance_m, 0.2, 1e-12);
  EXPECT_EQ(goal->cell, (Cell{5, 3}));  // lowest index among the four equally near cells
  // Marker right behind the wall (x = 13): the nearest cells are behind it and unreachable.
  goal = FindGoalCell(m, {1.35, 0.55}, reach, kCostMaxNonLethal, o);
  EXPECT_FALSE(goal);
  // Marker on the wall itself: it may leave its own obstacle on either side; the near side is
  // reachable.
  goal = FindGoalCell(m, {1.25, 0.55}, reach, kCostMaxNonLethal, o);
  ASSERT_TRUE(goal);
  EXPECT_EQ(goal->cell, (Cell{11, 5}));
}

TEST(FindGoalCell, MarkerInClosedUnmappedRoomIsUnreachable) {
  // The true grid of a simulated building marks a closed room as unknown: with unknown space
  // lethal, the search must not walk through the unknown room and its wall to the outside.
  const GridFrame frame = Frame(80, 60, 0.05);
  std::vector<int8_t> occ(frame.size(), 0);
  for (int y = 20; y <= 40; ++y) {
    for (int x = 40; x <= 60; ++x) {
      const bool wall = x == 40 || x == 60 || y == 20 || y == 40;
      occ[frame.Index({x, y})] = wall ? 100 : -1;
    }
  }
  for (const UnknownSpace policy : {UnknownSpace::kLethal, UnknownSpace::kFree}) {
    CostmapOptions co;
    co.unknown = policy;
    const Costmap m = BuildCostmap(frame, occ, {}, co);
    const auto reach = ReachableFrom(m, {5, 5}, kCostMaxNonLethal);
    GoalSearchOptions o;
    // Marker in the room 0.3 m from its wall: outside cells are only ~0.75 m away.
    EXPECT_FALSE(FindGoalCell(m, frame.Center({46, 30}), reach, kCostMaxNonLethal, o));
    // The same distance outside the wall: found, on the near side.
    const auto outside = FindGoalCell(m, frame.Center({34, 30}), reach, kCostMaxNonLethal, o);
    ASSERT_TRUE(outside);
    EXPECT_LT(outside->cell.x, 40);
  }
}

// A wall with a gap above it, and the planned path from its west side to its east side.
struct WallEnd {
  GridFrame frame = Frame(120, 80, 0.05);
  std::vector<int8_t> occ;
  CostmapOptions co;
  Costmap m;
  PlannerOptions o;
  std::optional<GridPath> p;
  std::vector<Eigen::Vector2d> raw;
  WallEnd() : occ(frame.size(), 0) {
    for (int y = 0; y < 55; ++y) occ[frame.Index({60, y})] = 100;
    m = BuildCostmap(frame, occ, {}, co);
    p = PlanPath(m, {10, 10}, {110, 10}, o);
    if (p) raw = CellCenters(frame, p->cells);
  }
};

TEST(SmoothPath, ShortcutsStayClearAndShorten) {
  const WallEnd w;
  ASSERT_TRUE(w.p);
  const auto& [frame, occ_unused, co, m, o, p, raw] = w;
  const auto smooth = SmoothPath(m, raw, o.max_cost);
  ASSERT_GE(smooth.size(), 3u);
  EXPECT_LT(smooth.size(), 8u);
  EXPECT_EQ(smooth.front(), raw.front());
  EXPECT_EQ(smooth.back(), raw.back());
  EXPECT_LT(PolylineLength(smooth), p->length_m);
  for (size_t i = 1; i < smooth.size(); ++i) {
    EXPECT_TRUE(SegmentClear(m, smooth[i - 1], smooth[i], o.max_cost));
  }
  // Exact footprint check: every sample is farther than the radius from every wall square.
  for (size_t i = 1; i < smooth.size(); ++i) {
    for (int k = 0; k <= 200; ++k) {
      const Eigen::Vector2d q = smooth[i - 1] + (smooth[i] - smooth[i - 1]) * (k / 200.0);
      const double dx = std::max({frame.Center({60, 0}).x() - 0.025 - q.x(), 0.0,
                                  q.x() - frame.Center({60, 0}).x() - 0.025});
      const double dy = std::max(q.y() - 55 * 0.05, 0.0);
      EXPECT_GT(std::hypot(dx, dy), co.footprint_radius_m);
    }
  }
}

// The exact traversal against dense sampling: on random costmaps, a random segment is clear
// exactly when every one of 20000 samples along it lies in a traversable cell.
TEST(SegmentCellsClear, MatchesDenseSampling) {
  std::mt19937 rng(11);
  Costmap m = RawCostmap(30, 20);
  for (auto& c : m.costs) c = (rng() % 12 == 0) ? kCostLethal : kCostFree;
  std::uniform_real_distribution<double> ux(0.0, 30.0), uy(0.0, 20.0);
  int clear = 0;
  for (int k = 0; k < 3000; ++k) {
    const Eigen::Vector2d a(ux(rng), uy(rng));
    const Eigen::Vector2d b = a + Eigen::Vector2d(ux(rng) - 15.0, uy(rng) - 10.0) * 0.3;
    bool sampled = true;
    for (int i = 0; i <= 20000 && sampled; ++i) {
      sampled = Traversable(m, m.frame.CellAt(a + (b - a) * (i / 20000.0)), kCostMaxNonLethal);
    }
    ASSERT_EQ(SegmentCellsClear(m, a, b, kCostMaxNonLethal), sampled) << k;
    clear += sampled;
  }
  EXPECT_GT(clear, 300);
  EXPECT_LT(clear, 2700);
  // Exactly through a corner: the cells on both sides count (no squeezing between two diagonal
  // obstacles), as PlanPath's no-corner-cutting rule.
  Costmap c = RawCostmap(3, 3);
  SetCost(c, 1, 0, kCostLethal);
  EXPECT_FALSE(SegmentCellsClear(c, {0.5, 0.5}, {1.5, 1.5}, kCostMaxNonLethal));
  EXPECT_TRUE(SegmentCellsClear(c, {0.5, 1.5}, {1.5, 2.5}, kCostMaxNonLethal));
}

// Around the end of a wall the shortened path is the taut string: two tangents to the circle of
// the inscribed radius about the wall's end cell, and the arc between them (within 1 %), while
// the line-of-sight smoothing of the same cells stays longer. Every segment is clear.
TEST(ShortenPath, ReachesTheTautStringAroundAWallEnd) {
  const WallEnd w;
  ASSERT_TRUE(w.p);
  const auto taut = ShortenPath(w.m, w.raw, w.o.max_cost);
  EXPECT_EQ(taut, ShortenPath(w.m, w.raw, w.o.max_cost));  // deterministic
  EXPECT_EQ(taut.front(), w.raw.front());
  EXPECT_EQ(taut.back(), w.raw.back());
  for (size_t i = 1; i < taut.size(); ++i) {
    EXPECT_TRUE(SegmentCellsClear(w.m, taut[i - 1], taut[i], w.o.max_cost)) << i;
  }
  const double r = w.co.InscribedRadius(0.05);
  const Eigen::Vector2d end = w.frame.Center({60, 54});
  auto tangent = [&](const Eigen::Vector2d& q) {
    return std::sqrt((q - end).squaredNorm() - r * r);
  };
  const Eigen::Vector2d s = w.raw.front() - end, g = w.raw.back() - end;
  const double between = 2 * M_PI - std::acos(s.dot(g) / (s.norm() * g.norm()));
  const double arc = between - std::acos(r / s.norm()) - std::acos(r / g.norm());
  const double taut_length = tangent(w.raw.front()) + tangent(w.raw.back()) + r * arc;
  const double length = PolylineLength(taut);
  std::printf("taut string %.4f m, shortened %.4f m, line of sight %.4f m, grid %.4f m\n",
              taut_length, length, PolylineLength(SmoothPath(w.m, w.raw, w.o.max_cost)),
              w.p->length_m);
  EXPECT_NEAR(length, taut_length, 0.01 * taut_length);
  EXPECT_LT(length, PolylineLength(SmoothPath(w.m, w.raw, w.o.max_cost)));
  // With a margin: the new segments keep 0.1 m more from the wall (cells at most that cost).
  const uint8_t margin_cost = w.co.CostAtDistance(r + 0.1, 0.05);
  const auto wide = ShortenPath(w.m, w.raw, margin_cost);
  const std::vector<float> d = DistanceToSources(w.frame, [&] {
    std::vector<uint8_t> src(w.frame.size());
    for (size_t i = 0; i < src.size(); ++i) src[i] = w.occ[i] == 100;
    return src;
  }());
  double nearest = 1e9;
  for (size_t i = 1; i + 1 < wide.size(); ++i)
    nearest = std::min<double>(nearest, d[w.frame.Index(w.frame.CellAt(wide[i]))]);
  EXPECT_GE(nearest, r + 0.1 - 1e-3);
  EXPECT_GT(PolylineLength(wide), length);
  EXPECT_LT(PolylineLength(wide), length + 0.1 * arc + 0.02);
}

TEST(CostmapOptions, CostAtDistanceIsBuildCostmapsCost) {
  const GridFrame frame = Frame(61, 61, 0.05);
  std::vector<int8_t> occ(frame.size(), 0);
  occ[frame.Index({30, 30})] = 100;
  CostmapOptions o;
  const Costmap m = BuildCostmap(frame, occ, {}, o);
  for (int x = 30; x < 61; ++x) {
    EXPECT_EQ(m.at({x, 30}), o.CostAtDistance((x - 30) * 0.05, 0.05)) << x;
    EXPECT_EQ(m.at({x, x}), o.CostAtDistance((x - 30) * 0.05 * kSqrt2, 0.05)) << x;
  }
}

}  // namespace
}  // namespace strata::planning
