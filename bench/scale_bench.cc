// Issue 10 scaling (a harness, not Google Benchmark): simulated laser logs of 2, 10 and 60
// minutes through the laser pipeline (match -> loopclose -> optimize -> rasterize), each stage
// run as its tool with its wall time, CPU time (user + system, wait4) and peak RSS; then the
// stages that parallelise (--threads) at 1 and 2 threads on the 10-minute log, with the
// outputs compared byte for byte. Prints the curve (per-minute costs should stay flat if time
// grows at most linearly) and exits 1 if a stage fails or a thread count changes a byte.
//
// The log: examples/ward.json (STRATA_SOURCE_DIR, default the current folder) with its route
// repeated as many laps as the duration needs, strata-sim --no-rgbd --max-duration S.
// Then the RGB-D chain's stages with --threads (sim, extract, match --sensor visual, loopclose
// --sensor visual, optimize --robust dcs, label) at 1 and 2 threads on a short simulated RGB-D log
// (ward, 5 Hz camera), each 2-thread stage reading the 2-thread upstream, outputs compared byte
// for byte.
// Environment: STRATA_SCALE_MINUTES (comma list, default "2,10,60"), STRATA_SCALE_THREADS_MINUTES
// (the log of the thread comparison, default 10; 0 skips it), STRATA_SCALE_RGBD_SECONDS (the
// RGB-D log, default 30; 0 skips it).
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace {
namespace fs = std::filesystem;

struct Run {
  double wall_s = 0, cpu_s = 0;
  long peak_rss_kib = 0;
  int exit_code = 0;
};

fs::path BinDir() { return fs::read_symlink("/proc/self/exe").parent_path(); }

// Runs argv (stdout and stderr to `log_file`), measured with wait4.
Run Exec(const std::vector<std::string>& argv, const fs::path& log_file) {
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    std::FILE* f = std::fopen(log_file.c_str(), "w");
    if (f != nullptr) {
      dup2(fileno(f), 1);
      dup2(fileno(f), 2);
    }
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execv(args[0], args.data());
    _exit(127);
  }
  Run r;
  int status = 0;
  rusage usage{};
  wait4(pid, &status, 0, &usage);
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.cpu_s = usage.ru_utime.tv_sec + 1e-6 * usage.ru_utime.tv_usec + usage.ru_stime.tv_sec +
            1e-6 * usage.ru_stime.tv_usec;
  r.peak_rss_kib = usage.ru_maxrss;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

std::vector<int> MinutesList(const char* env, const std::vector<int>& fallback) {
  const char* v = std::getenv(env);
  if (v == nullptr) return fallback;
  std::vector<int> out;
  std::stringstream list(v);
  for (std::string item; std::getline(list, item, ',');) {
    if (!item.empty()) out.push_back(std::atoi(item.c_str()));
  }
  return out;
}

// The ward with its route repeated to last `seconds`.
fs::path WriteWorld(const fs::path& ward, double seconds, const fs::path& dir) {
  std::ifstream in(ward);
  nlohmann::json w = nlohmann::json::parse(in);
  const nlohmann::json lap = w["route"]["waypoints"];
  const int laps = static_cast<int>(std::ceil(seconds / 100.0)) + 1;  // a lap is about 130 s
  nlohmann::json waypoints = nlohmann::json::array();
  for (int i = 0; i < laps; ++i) {
    for (const auto& p : lap) waypoints.push_back(p);
  }
  w["route"]["waypoints"] = waypoints;
  w["max_duration_s"] = seconds;
  const fs::path out = dir / "world.json";
  std::ofstream(out) << w.dump(1);
  return out;
}

bool SameBytes(const fs::path& a, const fs::path& b) {
  std::ifstream fa(a, std::ios::binary), fb(b, std::ios::binary);
  std::stringstream sa, sb;
  sa << fa.rdbuf();
  sb << fb.rdbuf();
  return fa.good() == fb.good() && sa.str() == sb.str();
}

// Every regular file under `a` equals the one at the same place under `b` (and vice versa), but
// resources.json (the run's own times and memory, run-dependent by design).
bool SameTree(const fs::path& a, const fs::path& b, std::string* differing) {
  std::vector<fs::path> files;
  auto compared = [](const fs::directory_entry& e) {
    return e.is_regular_file() && e.path().filename() != "resources.json";
  };
  for (const auto& e : fs::recursive_directory_iterator(a)) {
    if (compared(e)) files.push_back(fs::relative(e.path(), a));
  }
  size_t count_b = 0;
  for (const auto& e : fs::recursive_directory_iterator(b)) count_b += compared(e);
  if (count_b != files.size()) {
    *differing = "file count";
    return false;
  }
  for (const auto& f : files) {
    if (!SameBytes(a / f, b / f)) {
      *differing = f.string();
      return false;
    }
  }
  return true;
}

const char* const kStages[] = {"match", "loopclose", "optimize", "rasterize"};

std::vector<std::string> StageArgs(const std::string& stage, const fs::path& log,
                                   const fs::path& work, const fs::path& out, int threads) {
  const std::string bin = (BinDir() / ("strata-" + stage)).string();
  std::vector<std::string> a;
  if (stage == "match") a = {bin, log.string(), "--sensor", "laser"};
  if (stage == "loopclose") a = {bin, (work / "match").string(), log.string(), "--sensor", "laser"};
  if (stage == "optimize") a = {bin, (work / "loopclose").string()};
  if (stage == "rasterize") a = {bin, (work / "optimize").string(), log.string()};
  if (threads > 0) {
    a.push_back("--threads");
    a.push_back(std::to_string(threads));
  }
  a.push_back("--out");
  a.push_back(out.string());
  return a;
}

// Tools with a --threads option.
bool HasThreads(const std::string& stage) {
  const Run r = Exec({(BinDir() / ("strata-" + stage)).string(), "--help"}, "/tmp/.strata-help");
  std::ifstream in("/tmp/.strata-help");
  std::stringstream s;
  s << in.rdbuf();
  fs::remove("/tmp/.strata-help");
  return r.exit_code == 0 && s.str().find("--threads") != std::string::npos;
}

}  // namespace

int main() {
  const char* src = std::getenv("STRATA_SOURCE_DIR");
  const fs::path ward =
      (src != nullptr ? fs::path(src) : fs::current_path()) / "examples/ward.json";
  if (!fs::exists(ward)) {
    std::fprintf(stderr, "scale_bench: %s not found (set STRATA_SOURCE_DIR)\n", ward.c_str());
    return 1;
  }
  char tmpl[] = "/tmp/strata-scale-bench.XXXXXX";
  const fs::path scratch = mkdtemp(tmpl);
  bool ok = true;
  struct Row {
    int minutes = 0;
    int64_t scans = 0, keyframes = 0, loops = 0, candidates = 0;
    Run sim;
    std::map<std::string, Run> stage;
  };
  std::vector<Row> rows;
  const std::vector<int> minutes = MinutesList("STRATA_SCALE_MINUTES", {2, 10, 60});
  const int thread_minutes = MinutesList("STRATA_SCALE_THREADS_MINUTES", {10}).at(0);
  std::map<int, fs::path> logs;
  auto make_log = [&](int m) -> fs::path {
    if (logs.count(m)) return logs[m];
    const fs::path dir = scratch / ("log" + std::to_string(m));
    fs::create_directories(dir);
    const fs::path world = WriteWorld(ward, 60.0 * m, dir);
    const Run sim =
        Exec({(BinDir() / "strata-sim").string(), world.string(), "--no-rgbd", "--max-duration",
              std::to_string(60 * m), "--out", (dir / "log").string()},
             dir / "sim.txt");
    if (sim.exit_code != 0) {
      std::fprintf(stderr, "scale_bench: strata-sim failed for %d min (see %s)\n", m,
                   (dir / "sim.txt").c_str());
      return {};
    }
    logs[m] = dir / "log";
    return logs[m];
  };
  for (int m : minutes) {
    Row row;
    row.minutes = m;
    const auto sim_start = std::chrono::steady_clock::now();
    const fs::path log = make_log(m);
    row.sim.wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - sim_start).count();
    if (log.empty()) {
      ok = false;
      continue;
    }
    const fs::path work = scratch / ("work" + std::to_string(m));
    fs::create_directories(work);
    for (const char* stage : kStages) {
      const Run r =
          Exec(StageArgs(stage, log, work, work / stage, 0), work / (std::string(stage) + ".txt"));
      row.stage[stage] = r;
      if (r.exit_code != 0) {
        std::fprintf(stderr, "scale_bench: strata-%s failed (%d) on the %d-minute log\n", stage,
                     r.exit_code, m);
        ok = false;
        break;
      }
    }
    if (fs::exists(work / "loopclose/manifest.json")) {
      std::ifstream in(work / "loopclose/manifest.json");
      const nlohmann::json j = nlohmann::json::parse(in);
      row.loops = j["loops"]["accepted"];
      row.candidates = j["loops"]["candidates"];
    }
    if (fs::exists(work / "match/manifest.json")) {
      std::ifstream in(work / "match/manifest.json");
      const nlohmann::json j = nlohmann::json::parse(in);
      row.scans = j["front_end"].value("scans", 0);
      row.keyframes = j["front_end"].value("keyframes", 0);
    }
    rows.push_back(row);
  }

  std::printf("laser pipeline on simulated ward logs (laser + odometry, route repeated)\n");
  std::printf("CPU seconds (user + system) are the figures to read on a shared machine\n\n");
  std::printf("%7s %7s %6s %6s %7s  %-10s %8s %8s %9s %10s\n", "minutes", "scans", "keyfr", "loops",
              "cands", "stage", "wall_s", "cpu_s", "peak_MiB", "cpu_s/min");
  for (const Row& r : rows) {
    double total_cpu = 0, total_wall = 0;
    long peak = 0;
    for (const char* stage : kStages) {
      if (!r.stage.count(stage)) continue;
      const Run& s = r.stage.at(stage);
      total_cpu += s.cpu_s;
      total_wall += s.wall_s;
      peak = std::max(peak, s.peak_rss_kib);
      std::printf("%7d %7lld %6lld %6lld %7lld  %-10s %8.2f %8.2f %9.1f %10.3f\n", r.minutes,
                  static_cast<long long>(r.scans), static_cast<long long>(r.keyframes),
                  static_cast<long long>(r.loops), static_cast<long long>(r.candidates), stage,
                  s.wall_s, s.cpu_s, s.peak_rss_kib / 1024.0, s.cpu_s / r.minutes);
    }
    std::printf("%7d %7s %6s %6s %7s  %-10s %8.2f %8.2f %9.1f %10.3f   (sim %.1f s wall)\n",
                r.minutes, "", "", "", "", "total", total_wall, total_cpu, peak / 1024.0,
                total_cpu / r.minutes, r.sim.wall_s);
  }
  // Growth between every two lengths: CPU ratio and exponent log(ratio) / log(data ratio) per
  // stage and for the pipeline (1 = linear); loopclose also per candidate.
  if (rows.size() >= 2) {
    std::printf("\ngrowth (CPU ratio, exponent; 1.00 = linear)\n");
    std::printf("%-9s %5s", "minutes", "data");
    for (const char* stage : kStages) std::printf(" %18s", stage);
    std::printf(" %18s %18s\n", "pipeline", "loopclose/cand");
    for (size_t i = 0; i + 1 < rows.size(); ++i) {
      for (size_t k = i + 1; k < rows.size(); ++k) {
        const Row& a = rows[i];
        const Row& b = rows[k];
        const double data = static_cast<double>(b.minutes) / a.minutes;
        auto column = [&](double ca, double cb) {
          if (ca <= 0 || cb <= 0) {
            std::printf(" %18s", "-");
            return;
          }
          std::printf("      x%6.2f %5.2f", cb / ca, std::log(cb / ca) / std::log(data));
        };
        std::printf("%3d -> %-3d x%4.1f", a.minutes, b.minutes, data);
        double ca = 0, cb = 0;
        for (const char* stage : kStages) {
          const double sa = a.stage.count(stage) ? a.stage.at(stage).cpu_s : 0.0;
          const double sb = b.stage.count(stage) ? b.stage.at(stage).cpu_s : 0.0;
          ca += sa;
          cb += sb;
          column(sa, sb);
        }
        column(ca, cb);
        // Per candidate the cost should stay flat: its ratio, not an exponent.
        const double pa = a.candidates > 0 && a.stage.count("loopclose")
                              ? a.stage.at("loopclose").cpu_s / a.candidates
                              : 0.0;
        const double pb = b.candidates > 0 && b.stage.count("loopclose")
                              ? b.stage.at("loopclose").cpu_s / b.candidates
                              : 0.0;
        if (pa > 0 && pb > 0) {
          std::printf("   %5.2f->%5.2f ms x%.2f", 1e3 * pa, 1e3 * pb, pb / pa);
        }
        std::printf("\n");
      }
    }
  }

  if (thread_minutes > 0) {
    const fs::path log = make_log(thread_minutes);
    if (log.empty()) return 1;
    std::printf("\nthreads on the %d-minute log (stages with --threads; upstream from 1 thread)\n",
                thread_minutes);
    std::printf("%-10s %10s %10s %10s %10s %9s  %s\n", "stage", "wall_1", "wall_2", "cpu_1",
                "cpu_2", "speed-up", "outputs");
    const fs::path w1 = scratch / "threads1", w2 = scratch / "threads2";
    for (const char* stage : kStages) {
      const bool threaded = HasThreads(stage);
      const Run r1 = Exec(StageArgs(stage, log, w1, w1 / stage, threaded ? 1 : 0),
                          scratch / (std::string(stage) + "-1.txt"));
      if (r1.exit_code != 0) {
        ok = false;
        break;
      }
      if (!threaded) {
        fs::create_directories(w2);
        fs::copy(w1 / stage, w2 / stage, fs::copy_options::recursive);
        std::printf("%-10s %10.2f %10s %10.2f %10s %9s  (single-threaded)\n", stage, r1.wall_s, "-",
                    r1.cpu_s, "-", "-");
        continue;
      }
      // The same layout as the 1-thread run (manifests name their inputs relative to themselves):
      // the 2-thread stages read the 2-thread (or copied single-threaded) upstream folders.
      const Run r2 =
          Exec(StageArgs(stage, log, w2, w2 / stage, 2), scratch / (std::string(stage) + "-2.txt"));
      std::string differing;
      const bool same = r2.exit_code == 0 && SameTree(w1 / stage, w2 / stage, &differing);
      if (!same) ok = false;
      std::printf(
          "%-10s %10.2f %10.2f %10.2f %10.2f %8.2fx  %s\n", stage, r1.wall_s, r2.wall_s, r1.cpu_s,
          r2.cpu_s, r1.wall_s / r2.wall_s,
          same ? "byte-identical (resources.json aside)" : ("DIFFER: " + differing).c_str());
    }
  }
  const int rgbd_seconds = MinutesList("STRATA_SCALE_RGBD_SECONDS", {30}).at(0);
  if (rgbd_seconds > 0) {
    std::printf(
        "\nthreads on the RGB-D chain (%d s simulated ward log with 5 Hz RGB-D frames; each "
        "2-thread stage reads the 2-thread upstream)\n",
        rgbd_seconds);
    std::printf("%-10s %10s %10s %10s %10s %9s  %s\n", "stage", "wall_1", "wall_2", "cpu_1",
                "cpu_2", "speed-up", "outputs");
    const fs::path dir = scratch / "rgbd";
    fs::create_directories(dir);
    const fs::path world = WriteWorld(ward, rgbd_seconds, dir);
    const std::string bin = BinDir().string() + "/strata-";
    // argv of a stage for thread count t, its outputs in dir/t/<stage>.
    struct Stage {
      const char* name;
      std::vector<std::string> (*args)(const std::string& bin, const fs::path& world,
                                       const fs::path& w, int threads);
    };
    const Stage stages[] = {
        {"sim",
         [](const std::string& b, const fs::path& wd, const fs::path& w, int t) {
           return std::vector<std::string>{b + "sim", wd.string(),         "--max-duration",
                                           "0",       "--threads",         std::to_string(t),
                                           "--out",   (w / "sim").string()};
         }},
        {"extract",
         [](const std::string& b, const fs::path&, const fs::path& w, int t) {
           return std::vector<std::string>{b + "extract", (w / "sim").string(),
                                           "--threads",   std::to_string(t),
                                           "--out",       (w / "extract").string()};
         }},
        {"vmatch",
         [](const std::string& b, const fs::path&, const fs::path& w, int t) {
           return std::vector<std::string>{
               b + "match", (w / "extract").string(), "--sensor", "visual",
               "--threads", std::to_string(t),        "--out",    (w / "vmatch").string()};
         }},
        {"vloopclose",
         [](const std::string& b, const fs::path&, const fs::path& w, int t) {
           return std::vector<std::string>{b + "loopclose",
                                           (w / "vmatch").string(),
                                           (w / "extract").string(),
                                           "--sensor",
                                           "visual",
                                           "--threads",
                                           std::to_string(t),
                                           "--out",
                                           (w / "vloopclose").string()};
         }},
        {"voptimize",
         [](const std::string& b, const fs::path&, const fs::path& w, int t) {
           return std::vector<std::string>{
               b + "optimize", (w / "vloopclose").string(), "--robust", "dcs",
               "--threads",    std::to_string(t),           "--out",    (w / "voptimize").string()};
         }},
        {"label",
         [](const std::string& b, const fs::path&, const fs::path& w, int t) {
           return std::vector<std::string>{b + "label",
                                           (w / "sim").string(),
                                           (w / "voptimize/trajectory.tum").string(),
                                           "--db",
                                           (w / "objectdb").string(),
                                           "--threads",
                                           std::to_string(t),
                                           "--out",
                                           (w / "label").string()};
         }},
    };
    for (const Stage& stage : stages) {
      Run runs[2];
      bool failed = false;
      for (int t : {1, 2}) {
        const fs::path w = dir / std::to_string(t);
        fs::create_directories(w);
        if (std::string(stage.name) == "label") {
          // The object database of the log (strata-label build-db, single-threaded, not timed).
          std::ifstream in(w / "sim/manifest.json");
          const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
          const std::string db = j.is_object() ? j.value("object_database", "") : "";
          if (db.empty() || Exec({bin + "label", "build-db", (w / "sim" / db).string(), "--out",
                                  (w / "objectdb").string()},
                                 w / "build-db.txt")
                                    .exit_code != 0) {
            failed = true;
            break;
          }
        }
        runs[t - 1] = Exec(stage.args(bin, world, w, t), w / (std::string(stage.name) + ".txt"));
        if (runs[t - 1].exit_code != 0) failed = true;
      }
      std::string differing;
      const bool same =
          !failed && SameTree(dir / "1" / stage.name, dir / "2" / stage.name, &differing);
      if (failed) {
        std::printf("%-10s failed (see %s)\n", stage.name, dir.c_str());
        ok = false;
        break;
      }
      if (!same) ok = false;
      std::printf(
          "%-10s %10.2f %10.2f %10.2f %10.2f %8.2fx  %s\n", stage.name, runs[0].wall_s,
          runs[1].wall_s, runs[0].cpu_s, runs[1].cpu_s, runs[0].wall_s / runs[1].wall_s,
          same ? "byte-identical (resources.json aside)" : ("DIFFER: " + differing).c_str());
    }
  }
  std::error_code ec;
  if (std::getenv("STRATA_SCALE_KEEP") == nullptr) fs::remove_all(scratch, ec);
  return ok ? 0 : 1;
}
