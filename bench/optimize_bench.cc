// Pose-graph solve figures (printed, never asserted), on the eight SE-Sync benchmark graphs:
//   strata chi2     strata-optimize's default: chordal initialisation, then LM on the g2o χ²
//   strata sesync   --objective sesync: chordal initialisation, then LM on SE-Sync's F
//   plain ceres     the baseline of issue 10: autodiff residuals in the layout of Ceres'
//                   examples/slam (position and yaw / position and quaternion blocks), default
//                   Solver::Options, the odometry start (the file's vertices, or edges chained),
//                   the same g2o χ² with the correct (upper) square-root information
// For each: wall and process CPU seconds (the machine is shared: CPU time is the steadier
// figure), iterations, final χ² and F. The table at the end gives the speed-up of "strata chi2"
// over "plain ceres" and whether it reached an equal or lower χ².
// Environment: STRATA_DATA (data root), STRATA_BENCH_GRAPHS (comma list of file names to run).
#include <benchmark/benchmark.h>
#include <ceres/ceres.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <sstream>

#include "common/cpu_time.h"
#include "core/posegraph_solver/costs.h"
#include "core/posegraph_solver/solver.h"
#include "formats/posegraph/posegraph.h"
#include "tests/support/testing.h"

namespace {
using namespace strata;

struct Figures {
  double wall_s = 0, cpu_s = 0, chi2 = 0, sesync = 0;
  int iterations = 0;
};
std::map<std::string, std::map<std::string, Figures>> g_table;  // graph -> method -> figures

const char* const kGraphs[] = {"intel.g2o",          "CSAIL.g2o",      "manhattan.g2o",
                               "city10000.g2o",      "sphere2500.g2o", "torus3D.g2o",
                               "parking-garage.g2o", "cubicle.g2o"};

// ---- The plain set-up --------------------------------------------------------------------------

template <typename T>
T Wrap(const T& a) {
  const T two_pi = T(2.0 * M_PI);
  return a - two_pi * ceres::floor((a + T(M_PI)) / two_pi);
}

struct PlainSe2 {
  Pose2 z;
  Eigen::Matrix3d u;
  template <typename T>
  bool operator()(const T* pa, const T* ya, const T* pb, const T* yb, T* r) const {
    const Eigen::Matrix<T, 2, 2> ra = Eigen::Rotation2D<T>(ya[0]).toRotationMatrix();
    const Eigen::Matrix<T, 2, 1> d(pb[0] - pa[0], pb[1] - pa[1]);
    const Eigen::Matrix<T, 2, 1> l = ra.transpose() * d - Eigen::Matrix<T, 2, 1>(T(z.x), T(z.y));
    const Eigen::Matrix<T, 2, 2> rz = Eigen::Rotation2D<T>(T(z.yaw)).toRotationMatrix();
    Eigen::Matrix<T, 3, 1> e;
    e.template head<2>() = rz.transpose() * l;
    e(2) = Wrap(yb[0] - ya[0] - T(z.yaw));
    Eigen::Map<Eigen::Matrix<T, 3, 1>> out(r);
    out = u.cast<T>() * e;
    return true;
  }
};

struct PlainSe3 {
  Eigen::Quaterniond qz;
  Eigen::Vector3d tz;
  Eigen::Matrix<double, 6, 6> u;
  template <typename T>
  bool operator()(const T* pa, const T* qa_, const T* pb, const T* qb_, T* r) const {
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> ta(pa), tb(pb);
    const Eigen::Map<const Eigen::Quaternion<T>> qa(qa_), qb(qb_);
    const Eigen::Quaternion<T> qab = qa.conjugate() * qb;
    const Eigen::Matrix<T, 3, 1> tab = qa.conjugate() * (tb - ta);
    const Eigen::Quaternion<T> qd = qz.conjugate().cast<T>() * qab;
    Eigen::Matrix<T, 6, 1> e;
    e.template head<3>() = qz.conjugate().cast<T>() * (tab - tz.cast<T>());
    e.template tail<3>() =
        qd.w() < T(0) ? Eigen::Matrix<T, 3, 1>(-qd.vec()) : Eigen::Matrix<T, 3, 1>(qd.vec());
    Eigen::Map<Eigen::Matrix<T, 6, 1>> out(r);
    out = u.cast<T>() * e;
    return true;
  }
};

Figures SolvePlain(posegraph::Graph& g) {
  const auto ends = posegraph_solver::EdgeEndpoints(g);
  const size_t n = g.nodes.size();
  std::vector<double> pos(n * 3), rot(n * 4);
  for (size_t i = 0; i < n; ++i) {
    if (g.is_se2()) {
      pos[3 * i] = g.nodes[i].pose2.x;
      pos[3 * i + 1] = g.nodes[i].pose2.y;
      rot[4 * i] = g.nodes[i].pose2.yaw;
    } else {
      const Eigen::Quaterniond q(g.nodes[i].pose3.linear());
      for (int k = 0; k < 3; ++k) pos[3 * i + k] = g.nodes[i].pose3.translation()(k);
      rot[4 * i] = q.x();
      rot[4 * i + 1] = q.y();
      rot[4 * i + 2] = q.z();
      rot[4 * i + 3] = q.w();
    }
  }
  ceres::Problem problem;
  for (size_t k = 0; k < g.edges.size(); ++k) {
    const auto& e = g.edges[k];
    const size_t a = ends[k].first, b = ends[k].second;
    if (g.is_se2()) {
      auto* f = new PlainSe2{e.measurement2, posegraph_solver::SqrtInformation(e, g.dimension)};
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PlainSe2, 3, 2, 1, 2, 1>(f), nullptr,
                               &pos[3 * a], &rot[4 * a], &pos[3 * b], &rot[4 * b]);
    } else {
      auto* f = new PlainSe3{Eigen::Quaterniond(e.measurement3.linear()),
                             e.measurement3.translation(), posegraph_solver::SqrtInformation(e, g.dimension)};
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PlainSe3, 6, 3, 4, 3, 4>(f), nullptr,
                               &pos[3 * a], &rot[4 * a], &pos[3 * b], &rot[4 * b]);
    }
  }
  if (!g.is_se2()) {
    for (size_t i = 0; i < n; ++i) {
      if (problem.HasParameterBlock(&rot[4 * i]))
        problem.SetManifold(&rot[4 * i], new ceres::EigenQuaternionManifold);
    }
  }
  problem.SetParameterBlockConstant(&pos[0]);
  problem.SetParameterBlockConstant(&rot[0]);
  ceres::Solver::Options options;  // defaults
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  for (size_t i = 0; i < n; ++i) {
    if (g.is_se2()) {
      g.nodes[i].pose2 = {pos[3 * i], pos[3 * i + 1], NormalizeAngle(rot[4 * i])};
    } else {
      g.nodes[i].pose3.translation() = Eigen::Vector3d(pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]);
      g.nodes[i].pose3.linear() =
          Eigen::Quaterniond(rot[4 * i + 3], rot[4 * i], rot[4 * i + 1], rot[4 * i + 2])
              .normalized()
              .toRotationMatrix();
    }
  }
  Figures f;
  f.iterations = static_cast<int>(summary.iterations.size()) - 1;
  return f;
}

// ---- Benchmarks
// ----------------------------------------------------------------------------------

const posegraph::Graph& Load(const std::string& file) {
  static std::map<std::string, posegraph::Graph> cache;
  auto it = cache.find(file);
  if (it == cache.end()) {
    const auto path = strata::testing::DataPath("posegraphs/sesync/" + file);
    it = cache.emplace(file, posegraph::ReadAnyGraph(path)).first;
  }
  return it->second;
}

void Run(benchmark::State& state, const std::string& file, const std::string& method) {
  if (strata::testing::DataPath("posegraphs/sesync/" + file).empty()) {
    state.SkipWithError("data not found: set STRATA_DATA");
    return;
  }
  const posegraph::Graph& input = Load(file);
  Figures best;
  int runs = 0;
  for (auto _ : state) {
    // The best of up to kMaxRuns runs while the runs take under kRepeatBelowS each, for every
    // method alike: a single solve of a few milliseconds is dominated by the first-run costs
    // of the process (page faults, lazy binding, allocator growth), which would fall on
    // whichever method runs first.
    constexpr int kMaxRuns = 5;
    constexpr double kRepeatBelowS = 0.5;
    for (int run = 0; run < kMaxRuns; ++run) {
      ++runs;
      posegraph::Graph g = input;
      const auto wall0 = std::chrono::steady_clock::now();
      const double cpu0 = ProcessCpuSeconds();
      Figures f;
      if (method == "plain ceres") {
        f = SolvePlain(g);
      } else {
        posegraph_solver::SolveOptions options;
        options.objective =
            method == "strata sesync" ? posegraph_solver::Objective::kSeSync : posegraph_solver::Objective::kChi2;
        options.verbose = std::getenv("STRATA_BENCH_REPORT") != nullptr;
        Progress p = Progress::Silent();
        const posegraph_solver::SolveReport r = posegraph_solver::Solve(g, options, p);
        f.iterations = r.iterations;
        if (std::getenv("STRATA_BENCH_REPORT"))
          std::printf("init %.4f s\n%s\n", r.init_seconds, r.full_report.c_str());
      }
      f.cpu_s = ProcessCpuSeconds() - cpu0;
      f.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
      f.chi2 = posegraph_solver::Chi2(g);
      f.sesync = posegraph_solver::SeSyncObjective(g);
      if (best.cpu_s == 0 || f.cpu_s < best.cpu_s) best = f;
      if (f.cpu_s >= kRepeatBelowS) break;
    }
    state.SetIterationTime(best.wall_s);
  }
  state.counters["runs"] = runs;
  state.counters["cpu_s"] = best.cpu_s;
  state.counters["chi2"] = best.chi2;
  state.counters["F"] = best.sesync;
  state.counters["iterations"] = best.iterations;
  g_table[file][method] = best;
}

void PrintTable() {
  std::printf("\n%-19s %-14s %9s %9s %5s %14s %14s\n", "graph", "method", "wall_s", "cpu_s", "iter",
              "chi2", "F");
  for (const char* file : kGraphs) {
    if (!g_table.count(file)) continue;
    for (const auto& [method, f] : g_table[file]) {
      std::printf("%-19s %-14s %9.3f %9.3f %5d %14.6g %14.6g\n", file, method.c_str(), f.wall_s,
                  f.cpu_s, f.iterations, f.chi2, f.sesync);
    }
  }
  std::printf(
      "\nspeed-up of strata chi2 over plain ceres (CPU time), and final chi2 ratio (strata / "
      "plain):\n");
  for (const char* file : kGraphs) {
    if (!g_table.count(file) || !g_table[file].count("plain ceres") ||
        !g_table[file].count("strata chi2"))
      continue;
    const Figures& s = g_table[file]["strata chi2"];
    const Figures& p = g_table[file]["plain ceres"];
    std::printf("%-19s %6.2fx cpu %6.2fx wall   chi2 %.6g vs %.6g (%.4f)%s\n", file,
                p.cpu_s / s.cpu_s, p.wall_s / s.wall_s, s.chi2, p.chi2, s.chi2 / p.chi2,
                s.chi2 <= p.chi2 * (1 + 1e-6) ? "" : "  (plain is lower)");
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> graphs(std::begin(kGraphs), std::end(kGraphs));
  if (const char* only = std::getenv("STRATA_BENCH_GRAPHS")) {
    graphs.clear();
    std::stringstream list(only);
    for (std::string item; std::getline(list, item, ',');) graphs.push_back(item);
  }
  for (const std::string& file : graphs) {
    for (const char* method : {"strata chi2", "strata sesync", "plain ceres"}) {
      benchmark::RegisterBenchmark(("BM_Solve/" + file + "/" + method).c_str(),
                                   [file, method](benchmark::State& s) { Run(s, file, method); })
          ->Iterations(1)
          ->UseManualTime()
          ->Unit(benchmark::kMillisecond);
    }
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  PrintTable();
  return 0;
}
