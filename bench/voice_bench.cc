// Time per spoken destination (issue 20), printed, never asserted. On the simulated ward bundle
// (tests/voice/corpus.h MakeWardBundle) and the first STRATA_VOICE_UTTERANCES (default 20)
// marker utterances of the voice test set (espeak-ng + sox, made here):
//   route      `strata-route BUNDLE --voice WAV --out DIR`: the whole tool, as a front end runs
//              it per command (model load, one grammar per marker + the phone loop, the route)
//   floor      `pocketsphinx_continuous -infile WAV -jsgf G -dict D -hmm en-us`: PocketSphinx's
//              own command-line decoder on the same file, one grammar holding every marker's
//              terms (the same lead), with the same small dictionary (floor) and with the whole
//              cmudict (floor_cmudict, as in shared/NOTES.md)
//   in-process a Recognizer loaded once: Recognize (recognition) and PlanRoute (route) per
//              utterance, and the Recognizer's construction (model + grammars)
// Each process figure is the least of 3 runs (wall and CPU = user + system, wait4). The ratio
// route / floor is the cost of the n-best (markers + 1 decodes instead of 1) and of the stage.
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "common/cpu_time.h"
#include "common/error.h"
#include "common/file_io.h"
#include "stages/route/route.h"
#include "tests/support/testing.h"
#include "tests/voice/corpus.h"

extern char** environ;

namespace {
namespace fs = std::filesystem;
using namespace strata;

struct Timing {
  double wall_s = 1e9, cpu_s = 1e9;
  int exit_code = 0;
};

// The least wall and CPU time of `repeats` runs of argv (output to /dev/null).
Timing TimeProcess(const std::vector<std::string>& argv, int repeats) {
  Timing best;
  for (int k = 0; k < repeats; ++k) {
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    const auto start = std::chrono::steady_clock::now();
    pid_t pid = 0;
    if (posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ) != 0) {
      throw Error("cannot start " + argv[0]);
    }
    posix_spawn_file_actions_destroy(&actions);
    int status = 0;
    rusage usage{};
    wait4(pid, &status, 0, &usage);
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double cpu = usage.ru_utime.tv_sec + 1e-6 * usage.ru_utime.tv_usec +
                       usage.ru_stime.tv_sec + 1e-6 * usage.ru_stime.tv_usec;
    best.wall_s = std::min(best.wall_s, wall);
    best.cpu_s = std::min(best.cpu_s, cpu);
    best.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128;
  }
  return best;
}

std::string LoadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string a, b, c;
  in >> a >> b >> c;
  return a + " " + b + " " + c;
}

std::string CpuModel() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  }
  return "?";
}

// One JSGF grammar with every marker's terms: the <dest> lines of the per-marker grammars joined.
std::string CombinedGrammar(const route::Recognizer& recognizer, size_t markers) {
  std::string dest;
  for (size_t i = 0; i < markers; ++i) {
    const std::string& g = recognizer.grammar(i);
    const size_t at = g.find("<dest> = ");
    const size_t end = g.find(";\n", at);
    const std::string alternatives = g.substr(at + 9, end - at - 9);
    if (alternatives != "<VOID>") dest += (dest.empty() ? "" : " | ") + alternatives;
  }
  std::string g = recognizer.grammar(0);
  const size_t at = g.find("<dest> = ");
  return g.substr(0, at) + "<dest> = " + dest + ";\n";
}

}  // namespace

int main() {
  try {
    const char* count_env = std::getenv("STRATA_VOICE_UTTERANCES");
    const size_t count = count_env != nullptr ? std::stoul(count_env) : 20;
    const fs::path dir =
        fs::temp_directory_path() / ("strata-voice-bench-" + std::to_string(::getpid()));
    fs::create_directories(dir);
    const std::string load_before = LoadAverage();
    const fs::path bundle = voice_test::MakeWardBundle(dir);
    const route::Map map = route::LoadMap(bundle, false);
    std::vector<voice_test::Utterance> corpus;
    for (const auto& u : voice_test::MakeCorpus(voice_test::Set::kTest, map.places)) {
      if (!u.marker.empty() && corpus.size() < count) corpus.push_back(u);
    }
    const auto wavs = voice_test::Synthesize(corpus, dir / "wav", 2);
    route::Options options;
    const double construct_start = ProcessCpuSeconds();
    route::Recognizer recognizer(map.places, options.speech);
    const double construct_cpu = ProcessCpuSeconds() - construct_start;
    const fs::path grammar = dir / "all.jsgf", dictionary = dir / "small.dict";
    WriteFileAtomic(grammar, CombinedGrammar(recognizer, map.places.size()));
    WriteFileAtomic(dictionary, recognizer.dictionary());
    const std::string hmm = (options.speech.model_dir / "en-us").string();
    const std::string cmudict = (options.speech.model_dir / "cmudict-en-us.dict").string();
    const planning::Costmap costmap = route::MakeCostmap(map, options);
    const std::string route_tool = strata::testing::ToolPath("route").string();
    const std::string floor_tool = "/usr/bin/pocketsphinx_continuous";

    double sum_route_wall = 0, sum_route_cpu = 0, sum_floor_wall = 0, sum_floor_cpu = 0;
    double sum_cmudict_wall = 0, sum_cmudict_cpu = 0, sum_recognize = 0, sum_plan = 0,
           sum_audio = 0;
    int failures = 0;
    std::printf("voice_bench: %zu utterances of the test set, ward bundle with %zu markers\n",
                corpus.size(), map.places.size());
    std::printf("%-8s %6s | %9s %9s | %9s %9s | %9s %9s | %9s %9s | %s\n", "id", "audio", "route_w",
                "route_cpu", "floor_w", "floor_cpu", "cmud_w", "cmud_cpu", "recog", "plan", "text");
    for (size_t i = 0; i < corpus.size(); ++i) {
      const std::string wav = wavs[i].string();
      const Timing t_route = TimeProcess(
          {route_tool, bundle.string(), "--voice", wav, "--out", (dir / "out").string()}, 3);
      const Timing t_floor =
          TimeProcess({floor_tool, "-infile", wav, "-jsgf", grammar.string(), "-dict",
                       dictionary.string(), "-hmm", hmm, "-logfn", "/dev/null"},
                      3);
      const Timing t_cmudict = TimeProcess({floor_tool, "-infile", wav, "-jsgf", grammar.string(),
                                            "-dict", cmudict, "-hmm", hmm, "-logfn", "/dev/null"},
                                           3);
      const route::Pcm16 audio = route::ReadCommandWav(wavs[i], options.speech.max_seconds);
      const double t0 = ProcessCpuSeconds();
      const route::Recognition heard = recognizer.Recognize(audio);
      const double t1 = ProcessCpuSeconds();
      options.voice = wavs[i];
      std::string routed = "refused";
      try {
        routed = route::PlanRoute(map, costmap, options, &heard).marker_name;
      } catch (const Error&) {
      }
      const double t2 = ProcessCpuSeconds();
      failures += t_route.exit_code != 0 || t_floor.exit_code != 0 || routed != corpus[i].marker;
      const double seconds = audio.samples.size() / 16000.0;
      sum_audio += seconds;
      sum_route_wall += t_route.wall_s;
      sum_route_cpu += t_route.cpu_s;
      sum_floor_wall += t_floor.wall_s;
      sum_floor_cpu += t_floor.cpu_s;
      sum_cmudict_wall += t_cmudict.wall_s;
      sum_cmudict_cpu += t_cmudict.cpu_s;
      sum_recognize += t1 - t0;
      sum_plan += t2 - t1;
      std::printf(
          "%-8s %5.2fs | %8.3fs %8.3fs | %8.3fs %8.3fs | %8.3fs %8.3fs | %8.3fs %8.4fs | %s -> "
          "%s\n",
          corpus[i].id.c_str(), seconds, t_route.wall_s, t_route.cpu_s, t_floor.wall_s,
          t_floor.cpu_s, t_cmudict.wall_s, t_cmudict.cpu_s, t1 - t0, t2 - t1,
          corpus[i].text.c_str(), routed.c_str());
    }
    const double n = static_cast<double>(corpus.size());
    std::printf("\nmean per utterance (%.2f s of audio):\n", sum_audio / n);
    std::printf("  strata-route --voice (process)     wall %.3f s  CPU %.3f s\n",
                sum_route_wall / n, sum_route_cpu / n);
    std::printf("  pocketsphinx_continuous, small dict wall %.3f s  CPU %.3f s   (floor)\n",
                sum_floor_wall / n, sum_floor_cpu / n);
    std::printf("  pocketsphinx_continuous, cmudict    wall %.3f s  CPU %.3f s\n",
                sum_cmudict_wall / n, sum_cmudict_cpu / n);
    std::printf("  ratio route / floor                 wall %.2f    CPU %.2f\n",
                sum_route_wall / sum_floor_wall, sum_route_cpu / sum_floor_cpu);
    std::printf("  ratio route / floor with cmudict    wall %.2f    CPU %.2f\n",
                sum_route_wall / sum_cmudict_wall, sum_route_cpu / sum_cmudict_cpu);
    std::printf(
        "  in process: Recognize %.3f CPU s (%zu grammars + phone loop, %.2f x real "
        "time), PlanRoute %.4f CPU s; Recognizer construction %.3f CPU s once\n",
        sum_recognize / n, map.places.size(), sum_recognize / sum_audio, sum_plan / n,
        construct_cpu);
    std::printf("  utterances not routed right or a tool failing: %d\n", failures);
    std::printf("machine: %s, %u hardware threads; load average before %s, after %s\n",
                CpuModel().c_str(), std::thread::hardware_concurrency(), load_before.c_str(),
                LoadAverage().c_str());
    std::error_code ec;
    fs::remove_all(dir, ec);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "voice_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
