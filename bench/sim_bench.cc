// Figures for strata-sim (printed, never asserted):
//   BM_LaserScan      scans per second (682 beams) in the ward's corridor
//   BM_RgbdFrame      640x480 colour + depth frames per second (render only, one thread)
//   BM_RgbdFramePng   the same plus the PNG encoding of both images
//   BM_TrueDepth      the frame's rays cast alone (no shading, no noise), one thread
//   BM_TwoMinuteLog   wall time of the whole default log (examples/ward.json, seed 1) on
//                     STRATA_BENCH_THREADS threads (default 2)
// The ward is examples/ward.json under STRATA_SOURCE_DIR (default: the current folder).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "stages/sim/motion.h"
#include "stages/sim/png.h"
#include "stages/sim/scene.h"
#include "stages/sim/sensors.h"
#include "stages/sim/sim.h"
#include "stages/sim/world.h"

namespace {
namespace fs = std::filesystem;
using namespace strata::sim;

fs::path WardPath() {
  const char* env = std::getenv("STRATA_SOURCE_DIR");
  return (env != nullptr ? fs::path(env) : fs::current_path()) / "examples/ward.json";
}

const World& Ward() {
  static const World world = LoadWorld(WardPath());
  return world;
}

const Scene& WardScene() {
  static const Scene scene(Ward());
  return scene;
}

// Poses along the true route, so the figures average over what the log really sees.
std::vector<strata::Pose2> RoutePoses(int n) {
  const Trajectory t(Ward(), 1e9);
  std::vector<strata::Pose2> poses;
  for (int i = 0; i < n; ++i) poses.push_back(t.PoseAt(t.duration() * (i + 0.5) / n));
  return poses;
}

void BM_LaserScan(benchmark::State& state) {
  const auto poses = RoutePoses(64);
  size_t i = 0;
  for (auto _ : state) {
    Rng rng(i);
    benchmark::DoNotOptimize(
        SimulateScan(WardScene(), Ward().laser, poses[i++ % poses.size()], rng));
  }
  state.counters["scans_per_s"] =
      benchmark::Counter(state.iterations(), benchmark::Counter::kIsRate);
  state.counters["beams_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * Ward().laser.beam_count,
                         benchmark::Counter::kIsRate);
}
BENCHMARK(BM_LaserScan)->Unit(benchmark::kMicrosecond);

void BM_RgbdFrame(benchmark::State& state) {
  const auto poses = RoutePoses(16);
  const bool encode = state.range(0) != 0;
  size_t i = 0;
  for (auto _ : state) {
    Rng rng(i);
    const RgbdImages img = SimulateRgbd(WardScene(), Ward().camera, poses[i++ % poses.size()], rng);
    if (encode) {
      benchmark::DoNotOptimize(EncodeStoredColorPng(img.color, "color").data());
      benchmark::DoNotOptimize(EncodeDepthPng(img.depth, "depth").data());
    }
    benchmark::DoNotOptimize(img.depth.data);
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(state.iterations(), benchmark::Counter::kIsRate);
  state.counters["rays_per_s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * Ward().camera.width * Ward().camera.height,
      benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RgbdFrame)->Arg(0)->Unit(benchmark::kMillisecond)->Name("BM_RgbdFrame");
BENCHMARK(BM_RgbdFrame)->Arg(1)->Unit(benchmark::kMillisecond)->Name("BM_RgbdFramePng");

void BM_TrueDepth(benchmark::State& state) {
  const auto poses = RoutePoses(16);
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(TrueDepth(WardScene(), Ward().camera, poses[i++ % poses.size()]).data);
  }
  state.counters["rays_per_s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * Ward().camera.width * Ward().camera.height,
      benchmark::Counter::kIsRate);
}
BENCHMARK(BM_TrueDepth)->Unit(benchmark::kMillisecond);

void BM_TwoMinuteLog(benchmark::State& state) {
  const char* env = std::getenv("STRATA_BENCH_THREADS");
  Options o;
  o.world = WardPath();
  o.seed = 1;
  o.threads = env != nullptr ? std::atoi(env) : 2;
  o.out = fs::temp_directory_path() / "strata-sim-bench-log";
  for (auto _ : state) {
    fs::remove_all(o.out);
    Run(o);
  }
  const Trajectory t(Ward(), 1e9);
  state.counters["log_s"] = t.duration();
  state.counters["threads"] = o.threads;
  fs::remove_all(o.out);
}
BENCHMARK(BM_TwoMinuteLog)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
