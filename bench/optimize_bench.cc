// Pose-graph solve figures (printed, never asserted), on the eight SE-Sync benchmark graphs:
//   strata sesync   --objective sesync: chordal initialisation, the Riemannian trust region on
//                   SE-Sync's F, then SE-Sync's certificate (core/posegraph_solver/sesync.h)
//   strata chi2     strata-optimize's default: the same certified F solve, then LM on the g2o χ²
//   ceres examples  Ceres 2.1's examples/slam configuration: pose_graph_2d (x, y, yaw blocks,
//                   yaw normalised, max_num_iterations 100) and pose_graph_3d (position and
//                   quaternion blocks, residual (p_ab − p̃_ab, 2 vec(q̃_ab q_abᵀ)), max 200), both
//                   SPARSE_NORMAL_CHOLESKY, the odometry start (the file's vertices, or edges
//                   chained), the square-root information corrected to the upper factor U
//                   (the examples' matrixL() is only right for diagonal Ω; ../shared/NOTES.md)
// For each: process CPU and wall seconds (best of up to 5 runs under 0.5 s), iterations, final χ²
// and F; for strata sesync also the chordal initialisation, the solve and the certificate
// separately, and the certificate's verdict. The table at the end sets them beside SE-Sync's
// published times (IJRR 2019, Tables 1-2: a laptop Xeon, the algorithm without file I/O) and
// issue 23's goals for the 3D graphs; the machine's load averages are printed before and after.
// Environment: STRATA_DATA (data root), STRATA_BENCH_GRAPHS (comma list of file names to run).
#include <benchmark/benchmark.h>
#include <ceres/ceres.h>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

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
  double init_s = 0, certificate_s = 0, certificate_cpu_s = 0, lambda_min = 0, bound = 0;
  bool certified = false;
};

// SE-Sync's published times, seconds (reference/sesync_optimal_costs.csv).
const std::map<std::string, double> kSeSyncSeconds = {
    {"intel.g2o", 0.071},          {"CSAIL.g2o", 0.010},      {"manhattan.g2o", 0.080},
    {"city10000.g2o", 1.576},      {"sphere2500.g2o", 0.580}, {"torus3D.g2o", 0.284},
    {"parking-garage.g2o", 0.468}, {"cubicle.g2o", 0.754}};
// Issue 23's goals for the 3D graphs on this 2-core machine: within 2x of SE-Sync's times.
const std::map<std::string, double> kGoalSeconds = {
    {"torus3D.g2o", 0.6}, {"sphere2500.g2o", 1.2}, {"cubicle.g2o", 1.5}};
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

// pose_graph_3d's residual: the relative pose of b in a against the measurement, the rotation
// part as twice the vector of q̃_ab · q_abᵀ; r = U (δp, 2 vec δq).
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
    const Eigen::Quaternion<T> dq = qz.cast<T>() * qab.conjugate();
    Eigen::Matrix<T, 6, 1> e;
    e.template head<3>() = tab - tz.cast<T>();
    e.template tail<3>() = T(2.0) * dq.vec();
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
      auto* f =
          new PlainSe3{Eigen::Quaterniond(e.measurement3.linear()), e.measurement3.translation(),
                       posegraph_solver::SqrtInformation(e, g.dimension)};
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
  ceres::Solver::Options options;  // the examples' options
  options.max_num_iterations = g.is_se2() ? 100 : 200;
  options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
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
      if (method == "ceres examples") {
        f = SolvePlain(g);
      } else {
        posegraph_solver::SolveOptions options;
        options.objective = method == "strata sesync" ? posegraph_solver::Objective::kSeSync
                                                      : posegraph_solver::Objective::kChi2;
        options.verbose = std::getenv("STRATA_BENCH_REPORT") != nullptr;
        Progress p = Progress::Silent();
        const posegraph_solver::SolveReport r = posegraph_solver::Solve(g, options, p);
        f.iterations = r.iterations;
        f.init_s = r.init_seconds;
        f.certificate_s = r.certificate_seconds;
        f.certificate_cpu_s = r.sesync_report.certificate_cpu_seconds;
        f.certified = r.sesync_report.certificate.certified;
        f.lambda_min = r.sesync_report.certificate.lambda_min;
        f.bound = r.sesync_report.certificate.relative_suboptimality_bound;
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
  // Solve = chordal initialisation + trust region (CPU: the whole solve minus the certificate's
  // CPU); the certificate's share of it; solve + certificate against SE-Sync's published time
  // (which includes its verification) and, for the 3D graphs, against issue 23's goal (2x that
  // time); the Ceres examples' configuration in the same run.
  std::printf(
      "\nstrata sesync, CPU s: solve (chordal init + trust region), certificate, certificate / "
      "solve; total = solve + certificate against SE-Sync's published time and the 3D goal; the "
      "Ceres 2.1 examples' configuration in this run\n");
  std::printf("%-19s %7s %7s %6s %7s %8s %6s %5s %5s %8s %8s %9s %10s %9s\n", "graph", "solve",
              "cert", "cert/s", "total", "SE-Sync", "ratio", "goal", "met", "ceres_ex", "ceres/t",
              "certified", "lambda_min", "rel_bound");
  for (const char* file : kGraphs) {
    if (!g_table.count(file) || !g_table[file].count("strata sesync")) continue;
    const Figures& f = g_table[file]["strata sesync"];
    const double solve = f.cpu_s - f.certificate_cpu_s;
    const double sesync = kSeSyncSeconds.count(file) ? kSeSyncSeconds.at(file) : 0.0;
    const double goal = kGoalSeconds.count(file) ? kGoalSeconds.at(file) : 0.0;
    const double ceres =
        g_table[file].count("ceres examples") ? g_table[file]["ceres examples"].cpu_s : 0.0;
    char goal_text[16] = "-", met[8] = "-";
    if (goal > 0) {
      std::snprintf(goal_text, sizeof goal_text, "%.1f", goal);
      std::snprintf(met, sizeof met, "%s", f.cpu_s <= goal ? "yes" : "NO");
    }
    std::printf(
        "%-19s %7.3f %7.3f %5.0f%% %7.3f %8.3f %5.2fx %5s %5s %8.3f %7.1fx %9s %10.3g %9.3g\n",
        file, solve, f.certificate_cpu_s, 100.0 * f.certificate_cpu_s / solve, f.cpu_s, sesync,
        sesync > 0 ? f.cpu_s / sesync : 0.0, goal_text, met, ceres,
        ceres > 0 ? ceres / f.cpu_s : 0.0, f.certified ? "yes" : "NO", f.lambda_min, f.bound);
  }
  std::printf(
      "\nstrata sesync and strata chi2 against the Ceres examples' configuration (CPU time "
      "ratio; F and chi2 each reached):\n");
  for (const char* file : kGraphs) {
    if (!g_table.count(file) || !g_table[file].count("ceres examples")) continue;
    const Figures& p = g_table[file]["ceres examples"];
    for (const char* method : {"strata sesync", "strata chi2"}) {
      if (!g_table[file].count(method)) continue;
      const Figures& s = g_table[file][method];
      std::printf("%-19s %-14s %6.2fx cpu   F %.6g vs %.6g (%.4f)   chi2 %.6g vs %.6g (%.4f)\n",
                  file, method, p.cpu_s / s.cpu_s, s.sesync, p.sesync, p.sesync / s.sesync, s.chi2,
                  p.chi2, p.chi2 / s.chi2);
    }
  }
}

}  // namespace

// The machine's load averages (/proc/loadavg) with the time, printed before and after the run.
void PrintLoad(const char* when) {
  std::ifstream in("/proc/loadavg");
  std::string one, five, fifteen;
  in >> one >> five >> fifteen;
  const std::time_t now = std::time(nullptr);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  std::printf("load %s the run (%s): %s %s %s (1, 5, 15 min; %u CPUs)\n", when, stamp, one.c_str(),
              five.c_str(), fifteen.c_str(), std::thread::hardware_concurrency());
}

int main(int argc, char** argv) {
  PrintLoad("before");
  std::vector<std::string> graphs(std::begin(kGraphs), std::end(kGraphs));
  if (const char* only = std::getenv("STRATA_BENCH_GRAPHS")) {
    graphs.clear();
    std::stringstream list(only);
    for (std::string item; std::getline(list, item, ',');) graphs.push_back(item);
  }
  for (const std::string& file : graphs) {
    for (const char* method : {"strata chi2", "strata sesync", "ceres examples"}) {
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
  PrintLoad("after");
  return 0;
}
