// Visual loop closure (strata-loopclose --sensor visual) against the length of the log: on
// simulated ward logs of growing duration (strata-sim -> strata-extract), DetectLoops with the
// exact word scan over every word (the vocabulary before the tree) and with the vocabulary tree
// (the stage's default), each split into its parts (quantisation, likelihood over the inverted
// index, Bayes filter, geometric checks) in process CPU seconds, the curve (keyframes, CPU s,
// CPU s per keyframe), the growth exponent of each part (least squares of log CPU on log
// keyframes), and the accepted loops of each. Prints figures; asserts nothing.
// Usage: vocab_bench [SECONDS...] (default 40 80 160 320), from the source folder (or with
// STRATA_SOURCE_DIR set); strata-sim and strata-extract are taken beside the executable.
// VOCAB_BENCH_KEEP=DIR keeps (and reuses) the logs and extract folders there.
// Past the world's 180 s the route is repeated (scale_bench's laps).
// The graph is a chain over the keyframes (no front-end window): the loop candidates are those
// of the filter alone.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "common/cpu_time.h"
#include "common/manifest.h"
#include "formats/features/features.h"
#include "stages/loopclose/visual/visual_loopclose.h"

namespace {
namespace fs = std::filesystem;
using namespace strata;

// Appended piece by piece: GCC 12 warns (-Wrestrict, a false positive) on "'" + s + "'".
std::string Q(const fs::path& p) {
  std::string q = "'";
  q += p.string();
  q += '\'';
  return q;
}

void Run(const std::string& command) {
  if (std::system(command.c_str()) != 0) {
    std::fprintf(stderr, "vocab_bench: failed: %s\n", command.c_str());
    std::exit(1);
  }
}

// The ward with its route repeated (a lap is about 130 s) when `seconds` is past the world's
// own duration: the later laps revisit the rooms the first one saw.
fs::path World(const fs::path& ward, int seconds, const fs::path& dir) {
  Json w = ReadJsonFile(ward);
  if (seconds <= w.value("max_duration_s", 0.0)) return ward;
  const Json lap = w["route"]["waypoints"];
  Json waypoints = Json::array();
  for (int i = 0; i < seconds / 100 + 1; ++i) {
    for (const auto& p : lap) waypoints.push_back(p);
  }
  w["route"]["waypoints"] = waypoints;
  w["max_duration_s"] = seconds;
  const fs::path out = dir / ("world-" + std::to_string(seconds) + ".json");
  WriteJsonFile(out, w);
  return out;
}

// Slope of log(y) on log(x).
double Exponent(const std::vector<double>& x, const std::vector<double>& y) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const double n = static_cast<double>(x.size());
  for (size_t i = 0; i < x.size(); ++i) {
    const double a = std::log(x[i]), b = std::log(std::max(y[i], 1e-9));
    sx += a;
    sy += b;
    sxx += a * a;
    sxy += a * b;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

struct Row {
  double keyframes = 0, words = 0, total = 0;
  loopclose::visual::Timings t;
  int accepted = 0;
  std::set<std::pair<int64_t, int64_t>> loops;
};

}  // namespace

int main(int argc, char** argv) {
  const fs::path bin = fs::read_symlink("/proc/self/exe").parent_path();
  const char* src = std::getenv("STRATA_SOURCE_DIR");
  const fs::path here = src != nullptr ? fs::path(src) : fs::current_path();
  if (!fs::exists(here / "examples/ward.json")) {
    std::fprintf(stderr, "vocab_bench: %s not found (set STRATA_SOURCE_DIR)\n",
                 (here / "examples/ward.json").c_str());
    return 1;
  }
  std::vector<int> seconds;
  for (int i = 1; i < argc; ++i) seconds.push_back(std::atoi(argv[i]));
  if (seconds.empty()) seconds = {40, 80, 160, 320};
  const char* keep = std::getenv("VOCAB_BENCH_KEEP");
  fs::path work;
  if (keep) {
    work = keep;
    fs::create_directories(work);
  } else {
    std::string t = (fs::temp_directory_path() / "strata-vocab-bench.XXXXXX").string();
    if (!mkdtemp(t.data())) return 1;
    work = t;
  }
  const char* names[] = {"scan", "tree"};
  std::vector<Row> rows[2];
  std::printf("# visual loopclose on simulated ward logs (examples/ward.json, 5 Hz camera)\n");
  std::printf("%-5s %-6s %-9s %-7s %-9s %-8s %-8s %-8s %-8s %-8s %-8s\n", "mode", "log_s",
              "keyframes", "words", "quantize", "score", "filter", "verify", "cpu_s", "s_per_kf",
              "accepted");
  for (int s : seconds) {
    const fs::path log = work / ("log-" + std::to_string(s));
    const fs::path extract = work / ("extract-" + std::to_string(s));
    if (!fs::exists(extract / "manifest.json")) {
      if (!fs::exists(log / "manifest.json")) {
        Run(Q(bin / "strata-sim") + " " + Q(World(here / "examples/ward.json", s, work)) +
            " --max-duration " + std::to_string(s) + " --out " + Q(log) + " > /dev/null 2>&1");
      }
      Run(Q(bin / "strata-extract") + " " + Q(log) + " --out " + Q(extract) + " > /dev/null 2>&1");
      if (!keep) fs::remove_all(log);
    }
    const features::FeatureFile f = features::ReadExtractFolder(extract);
    size_t descriptors = 0;
    for (const auto& k : f.keyframes) descriptors += k.descriptors.size();
    std::printf("      log %d s: %zu keyframes, %zu descriptors\n", s, f.keyframes.size(),
                descriptors);
    const posegraph::Graph chain = loopclose::visual::ChainGraph(f);
    const char* only = std::getenv("VOCAB_BENCH_ONLY");  // "scan" or "tree": that mode alone
    for (int mode = 0; mode < 2; ++mode) {
      if (only && std::string(only) != names[mode]) {
        rows[mode].push_back(Row());
        continue;
      }
      loopclose::visual::Options o;
      o.progress = false;
      if (mode == 0) o.vocabulary.tree_min_words = INT64_MAX;
      // Tuning: VOCAB_TREE_MIN_WORDS, VOCAB_TREE_CHECKS override the stage's tree settings.
      if (mode == 1 && std::getenv("VOCAB_TREE_MIN_WORDS")) {
        o.vocabulary.tree_min_words = std::atoll(std::getenv("VOCAB_TREE_MIN_WORDS"));
      }
      if (mode == 1 && std::getenv("VOCAB_TREE_CHECKS")) {
        o.vocabulary.tree_checks = std::atoi(std::getenv("VOCAB_TREE_CHECKS"));
      }
      if (mode == 1 && std::getenv("VOCAB_TREE_BRANCHING")) {
        o.vocabulary.tree_branching = std::atoi(std::getenv("VOCAB_TREE_BRANCHING"));
      }
      const double start = ProcessCpuSeconds();
      const auto r = loopclose::visual::DetectLoops(f, chain, Eigen::Isometry3d::Identity(), o);
      Row row;
      row.total = ProcessCpuSeconds() - start;
      row.keyframes = static_cast<double>(f.keyframes.size());
      row.words = static_cast<double>(r.words);
      row.t = r.timings;
      row.accepted = r.accepted;
      for (const auto& c : r.candidates) {
        if (c.accepted) row.loops.insert({c.match, c.query});
      }
      std::printf("%-5s %-6d %-9.0f %-7.0f %-9.2f %-8.2f %-8.3f %-8.2f %-8.2f %-8.4f %-8d\n",
                  names[mode], s, row.keyframes, row.words, row.t.quantize_s, row.t.score_s,
                  row.t.filter_s, row.t.verify_s, row.total, row.total / row.keyframes,
                  row.accepted);
      std::fflush(stdout);
      rows[mode].push_back(std::move(row));
    }
    const Row& a = rows[0].back();
    const Row& b = rows[1].back();
    size_t common = 0;
    for (const auto& l : a.loops) common += b.loops.count(l);
    std::printf("      loops: scan %zu, tree %zu, in both %zu\n", a.loops.size(), b.loops.size(),
                common);
  }
  if (seconds.size() >= 2 && !std::getenv("VOCAB_BENCH_ONLY")) {
    std::printf("# growth exponent (CPU ~ keyframes^e, least squares over the logs)\n");
    std::printf("%-5s %-9s %-8s %-8s %-8s %-8s\n", "mode", "quantize", "score", "filter", "verify",
                "total");
    for (int mode = 0; mode < 2; ++mode) {
      std::vector<double> k, q, sc, fi, ve, to;
      for (const Row& r : rows[mode]) {
        k.push_back(r.keyframes);
        q.push_back(r.t.quantize_s);
        sc.push_back(r.t.score_s);
        fi.push_back(r.t.filter_s);
        ve.push_back(r.t.verify_s);
        to.push_back(r.total);
      }
      std::printf("%-5s %-9.2f %-8.2f %-8.2f %-8.2f %-8.2f\n", names[mode], Exponent(k, q),
                  Exponent(k, sc), Exponent(k, fi), Exponent(k, ve), Exponent(k, to));
    }
  }
  if (!keep) fs::remove_all(work);
  return 0;
}
