// Figures for strata-route (printed, never asserted):
//   BM_Costmap2000      costmap of a 2000 x 2000 building (exact distance transform + inflation)
//   BM_Dijkstra2000     Dijkstra corner to corner (about 140 m of path through rooms and doors)
//   BM_AStar2000        the same with A* (same cost, fewer expansions)
//   BM_Smooth2000       line-of-sight smoothing of that path
//   BM_Route2000        the whole query: costmap, reachability, goal cell, Dijkstra, smoothing
//   BM_BundleRoute      the whole query on the bundle in $STRATA_ROUTE_BUNDLE to each of its
//                       markers in turn (skipped when the variable is not set); the `make map`
//                       bundle of the simulated ward is the e2e suite's fixture:
//                       STRATA_ROUTE_BUNDLE=BUILD/tests/e2e/bundles/ward
// The 2000 x 2000 building: 10 m x 10 m rooms in a 10 x 10 block, 1 m doors in every wall at
// seeded positions, one seeded 0.6 m box per room.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <random>

#include "common/error.h"
#include "core/planning/costmap.h"
#include "core/planning/planner.h"
#include "stages/route/route.h"

namespace {
using namespace strata;
using namespace strata::planning;

struct Building {
  GridFrame frame{0.05, Eigen::Vector2d::Zero(), 2000, 2000};
  std::vector<int8_t> occupancy;
};

const Building& Big() {
  static const Building b = [] {
    Building b;
    b.occupancy.assign(b.frame.size(), 0);
    std::mt19937 rng(1);
    auto set = [&](int x, int y) {
      if (x >= 0 && y >= 0 && x < 2000 && y < 2000) b.occupancy[b.frame.Index({x, y})] = 100;
    };
    for (int k = 0; k <= 10; ++k) {  // walls every 200 cells, 2 cells thick
      for (int i = 0; i < 2000; ++i) {
        for (int t = 0; t < 2; ++t) {
          set(k * 200 + t - 1, i);
          set(i, k * 200 + t - 1);
        }
      }
    }
    for (int rx = 0; rx < 10; ++rx) {  // doors (20 cells) in the inner walls
      for (int ry = 0; ry < 10; ++ry) {
        const int ox = rx * 200, oy = ry * 200;
        const int dx = 40 + static_cast<int>(rng() % 120), dy = 40 + static_cast<int>(rng() % 120);
        if (rx < 9) {
          for (int i = 0; i < 20; ++i) {
            for (int t = -1; t <= 1; ++t)
              b.occupancy[b.frame.Index({ox + 199 + t, oy + dy + i})] = 0;
          }
        }
        if (ry < 9) {
          for (int i = 0; i < 20; ++i) {
            for (int t = -1; t <= 1; ++t)
              b.occupancy[b.frame.Index({ox + dx + i, oy + 199 + t})] = 0;
          }
        }
        const int bx = ox + 30 + static_cast<int>(rng() % 130),
                  by = oy + 30 + static_cast<int>(rng() % 130);
        for (int y = by; y < by + 12; ++y) {
          for (int x = bx; x < bx + 12; ++x) set(x, y);
        }
      }
    }
    return b;
  }();
  return b;
}

const Costmap& BigCostmap() {
  static const Costmap m = BuildCostmap(Big().frame, Big().occupancy, {}, CostmapOptions{});
  return m;
}

const Cell kStart{20, 20}, kGoal{1975, 1975};

void BM_Costmap2000(benchmark::State& state) {
  for (auto _ : state) {
    benchmark::DoNotOptimize(BuildCostmap(Big().frame, Big().occupancy, {}, CostmapOptions{}));
  }
}
BENCHMARK(BM_Costmap2000)->Unit(benchmark::kMillisecond);

void Plan(benchmark::State& state, bool astar) {
  PlannerOptions o;
  o.astar = astar;
  std::optional<GridPath> p;
  for (auto _ : state) {
    p = PlanPath(BigCostmap(), kStart, kGoal, o);
    benchmark::DoNotOptimize(p);
  }
  if (!p) {
    state.SkipWithError("no path");
    return;
  }
  state.counters["path_m"] = p->length_m;
  state.counters["expanded"] = static_cast<double>(p->expanded);
  state.counters["cost"] = p->cost;
}
void BM_Dijkstra2000(benchmark::State& state) { Plan(state, false); }
void BM_AStar2000(benchmark::State& state) { Plan(state, true); }
BENCHMARK(BM_Dijkstra2000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_AStar2000)->Unit(benchmark::kMillisecond);

void BM_Smooth2000(benchmark::State& state) {
  const auto p = PlanPath(BigCostmap(), kStart, kGoal, PlannerOptions{});
  const auto points = CellCenters(BigCostmap().frame, p->cells);
  std::vector<Eigen::Vector2d> smooth;
  for (auto _ : state) {
    smooth = SmoothPath(BigCostmap(), points, kCostMaxNonLethal);
    benchmark::DoNotOptimize(smooth);
  }
  state.counters["vertices"] = static_cast<double>(smooth.size());
  state.counters["smooth_m"] = PolylineLength(smooth);
}
BENCHMARK(BM_Smooth2000)->Unit(benchmark::kMillisecond);

void BM_Route2000(benchmark::State& state) {
  route::Map map;
  map.frame = Big().frame;
  map.occupancy = Big().occupancy;
  map.trajectory = {{1.0, 1.0, 0.0}};
  route::Options o;
  o.to = "98.75,98.75";
  double length = 0;
  for (auto _ : state) {
    const Costmap costmap = route::MakeCostmap(map, o);
    length = route::PlanRoute(map, costmap, o).length_m;
  }
  state.counters["path_m"] = length;
}
BENCHMARK(BM_Route2000)->Unit(benchmark::kMillisecond);

void BM_BundleRoute(benchmark::State& state) {
  const char* env = std::getenv("STRATA_ROUTE_BUNDLE");
  if (env == nullptr || *env == '\0') {
    state.SkipWithError("set STRATA_ROUTE_BUNDLE to a bundle folder");
    return;
  }
  const route::Map map = route::LoadMap(env, true);
  if (map.marker_names.empty()) {
    state.SkipWithError("the bundle has no markers");
    return;
  }
  route::Options o;
  size_t i = 0, routed = 0;
  for (auto _ : state) {
    o.to = map.marker_names[i++ % map.marker_names.size()];
    const Costmap costmap = route::MakeCostmap(map, o);
    try {
      benchmark::DoNotOptimize(route::PlanRoute(map, costmap, o));
      ++routed;
    } catch (const Error&) {
    }
  }
  state.counters["cells"] = static_cast<double>(map.frame.size());
  state.counters["routed"] = static_cast<double>(routed);
}
BENCHMARK(BM_BundleRoute)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
