// Laser stage throughput on the real mit-csail log (1988 scans, 424 s of data).
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>

#include "common/cpu_time.h"
#include "core/geometry/line_cells.h"
#include "stages/import/import.h"
#include "stages/loopclose/loopclose.h"
#include "stages/match/match.h"
#include "stages/rasterize/rasterize.h"

namespace {
namespace fs = std::filesystem;
using namespace strata;

struct Data {
  log::LogInfo info;
  std::vector<log::LaserScan> scans;
  std::vector<log::OdometrySample> odometry;
  match::LaserResult front_end;
  std::vector<std::vector<rasterize::Beam>> beams;
  grid::GridGeometry geometry;
  int64_t rays = 0;
};

Data* g_data = nullptr;
double g_raster_rays_per_s = 0, g_bresenham_rays_per_s = 0;

bool Load() {
  const char* env = std::getenv("STRATA_DATA");
  const fs::path root = env != nullptr ? fs::path(env) : fs::path("../shared/data");
  const fs::path clf = root / "carmen/mit-csail/mit-csail.clf";
  if (!fs::exists(clf)) {
    std::fprintf(stderr, "laser_bench: %s not found (set STRATA_DATA)\n", clf.c_str());
    return false;
  }
  const fs::path dir = fs::temp_directory_path() / "strata-laser-bench-log";
  import::Options o;
  o.source = "carmen";
  o.input = clf;
  o.out = dir;
  import::ImportCarmen(o, "laser_bench");
  const log::LogReader reader(dir);
  g_data = new Data;
  g_data->info = reader.info();
  g_data->scans = reader.ReadScans();
  g_data->odometry = reader.ReadOdometry();
  g_data->front_end =
      match::RunLaserFrontEnd(*g_data->info.laser, g_data->scans, g_data->odometry, {});
  rasterize::Options ro;
  for (size_t i = 0; i < g_data->scans.size(); ++i) {
    g_data->beams.push_back(rasterize::ScanBeams(g_data->scans[i], *g_data->info.laser,
                                                 g_data->front_end.scan_poses[i], ro));
    g_data->rays += static_cast<int64_t>(g_data->beams.back().size());
  }
  g_data->geometry = rasterize::BoundsOf(g_data->beams, ro);
  return true;
}

// Argument: worker threads inside each match (strata-match --threads). The front end's poses and
// edges must equal the 1-thread ones bit for bit (the run is reported as an error otherwise);
// cpu_s is the process CPU time per run (wall is the benchmark's own figure).
void BM_MatchFrontEnd(benchmark::State& state) {
  match::LaserOptions o;
  o.threads = static_cast<int>(state.range(0));
  bool same = true;
  const double cpu0 = ProcessCpuSeconds();
  for (auto _ : state) {
    auto r = match::RunLaserFrontEnd(*g_data->info.laser, g_data->scans, g_data->odometry, o);
    const match::LaserResult& ref = g_data->front_end;
    same = same && r.scan_poses.size() == ref.scan_poses.size() &&
           r.graph.edges.size() == ref.graph.edges.size();
    for (size_t i = 0; same && i < r.scan_poses.size(); ++i) {
      const Pose2 &a = r.scan_poses[i], &b = ref.scan_poses[i];
      same = a.x == b.x && a.y == b.y && a.yaw == b.yaw;
    }
    for (size_t k = 0; same && k < r.graph.edges.size(); ++k) {
      same = r.graph.edges[k].information2 == ref.graph.edges[k].information2;
    }
    benchmark::DoNotOptimize(r);
  }
  const double cpu_s = ProcessCpuSeconds() - cpu0;
  if (!same) state.SkipWithError("the front end differs from the 1-thread run");
  state.counters["cpu_s"] = cpu_s / state.iterations();
  state.counters["scans_per_s"] = benchmark::Counter(
      static_cast<double>(g_data->scans.size()) * state.iterations(), benchmark::Counter::kIsRate);
}

void BM_LoopClose(benchmark::State& state) {
  int accepted = 0;
  for (auto _ : state) {
    auto r = loopclose::CloseLoops(g_data->front_end.graph, *g_data->info.laser, g_data->scans, {});
    accepted = r.accepted;
  }
  state.counters["scans_per_s"] = benchmark::Counter(
      static_cast<double>(g_data->scans.size()) * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["keyframes_per_s"] = benchmark::Counter(
      static_cast<double>(g_data->front_end.graph.nodes.size()) * state.iterations(),
      benchmark::Counter::kIsRate);
  state.counters["accepted"] = accepted;
}

void BM_Rasterize(benchmark::State& state) {
  const rasterize::Options ro;
  const std::clock_t start = std::clock();
  for (auto _ : state) {
    rasterize::LogOddsGrid grid(g_data->geometry, ro);
    for (const auto& b : g_data->beams) grid.AddScan(b);
    benchmark::DoNotOptimize(grid);
  }
  const double s = static_cast<double>(std::clock() - start) / CLOCKS_PER_SEC;
  g_raster_rays_per_s = g_data->rays * static_cast<double>(state.iterations()) / s;
  state.counters["rays_per_s"] = benchmark::Counter(
      static_cast<double>(g_data->rays) * state.iterations(), benchmark::Counter::kIsRate);
}

// The baseline: the plain Bresenham walk per beam (core/geometry/line_cells.h) incrementing a
// counter per cell.
void BM_PlainBresenham(benchmark::State& state) {
  const grid::GridGeometry& g = g_data->geometry;
  const std::clock_t start = std::clock();
  for (auto _ : state) {
    std::vector<int32_t> counts(static_cast<size_t>(g.width) * g.height, 0);
    for (const auto& beams : g_data->beams) {
      for (const auto& b : beams) {
        const int x =
            static_cast<int>(std::floor((b.origin.x() - g.origin_m.x()) / g.resolution_m));
        const int y =
            static_cast<int>(std::floor((b.origin.y() - g.origin_m.y()) / g.resolution_m));
        const int ex = static_cast<int>(std::floor((b.end.x() - g.origin_m.x()) / g.resolution_m));
        const int ey = static_cast<int>(std::floor((b.end.y() - g.origin_m.y()) / g.resolution_m));
        geometry::ForEachLineCell(x, y, ex, ey, [&](int cx, int cy) {
          ++counts[static_cast<size_t>(cy) * g.width + cx];
        });
      }
    }
    benchmark::DoNotOptimize(counts);
  }
  const double s = static_cast<double>(std::clock() - start) / CLOCKS_PER_SEC;
  g_bresenham_rays_per_s = g_data->rays * static_cast<double>(state.iterations()) / s;
  state.counters["rays_per_s"] = benchmark::Counter(
      static_cast<double>(g_data->rays) * state.iterations(), benchmark::Counter::kIsRate);
}

BENCHMARK(BM_MatchFrontEnd)
    ->Arg(1)
    ->Arg(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2);
BENCHMARK(BM_LoopClose)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_Rasterize)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(BM_PlainBresenham)->Unit(benchmark::kMillisecond)->Iterations(5);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (!Load()) return 0;
  benchmark::RunSpecifiedBenchmarks();
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  std::printf("mit-csail: %zu scans, %zu keyframes, %lld rays\n", g_data->scans.size(),
              g_data->front_end.graph.nodes.size(), static_cast<long long>(g_data->rays));
  if (g_bresenham_rays_per_s > 0) {
    std::printf("rasterize / plain Bresenham: %.2f (rays per second %.3g vs %.3g)\n",
                g_raster_rays_per_s / g_bresenham_rays_per_s, g_raster_rays_per_s,
                g_bresenham_rays_per_s);
  }
  std::printf("peak memory: %.1f MiB\n", usage.ru_maxrss / 1024.0);
  benchmark::Shutdown();
  return 0;
}
