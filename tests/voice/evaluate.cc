#include "tests/voice/evaluate.h"

#include <atomic>
#include <cstdio>
#include <ctime>
#include <map>
#include <memory>
#include <thread>

#include "common/error.h"

namespace strata::voice_test {
namespace fs = std::filesystem;
using route::Verdict;

namespace {

double ThreadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

}  // namespace

std::vector<Decoded> DecodeAll(const std::vector<fs::path>& wavs,
                               const std::vector<route::NamedPlace>& places,
                               const route::VoiceOptions& options, int threads) {
  std::vector<Decoded> out(wavs.size());
  std::atomic<size_t> next{0};
  std::vector<std::string> errors(std::max(1, threads));
  auto work = [&](int worker) {
    try {
      route::Recognizer recognizer(places, options);
      for (size_t i; (i = next++) < wavs.size();) {
        const route::Pcm16 audio = route::ReadCommandWav(wavs[i], options.max_seconds);
        const double t0 = ThreadCpuSeconds();
        out[i].heard = recognizer.Recognize(audio);
        out[i].cpu_seconds = ThreadCpuSeconds() - t0;
      }
    } catch (const std::exception& e) {
      errors[worker] = e.what();
      next = wavs.size();
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::max(1, threads); ++t) pool.emplace_back(work, t);
  work(0);
  for (std::thread& t : pool) t.join();
  for (const std::string& e : errors) {
    if (!e.empty()) throw Error(e);
  }
  return out;
}

Scored Score(const Utterance& u, const route::Recognition& heard,
             const std::vector<route::NamedPlace>& places, const route::VoiceOptions& options) {
  Scored s;
  s.truth = u.marker.empty() ? "(none)" : u.marker;
  s.verdict = route::Judge(heard, options);
  s.outcome = s.verdict == Verdict::kAccepted ? places[heard.nbest[0].place].name : "refused";
  return s;
}

Summary Summarise(const std::vector<Scored>& scored) {
  Summary s;
  for (const Scored& x : scored) {
    if (x.truth == "(none)") {
      ++s.other_utterances;
      s.other_refused += x.outcome == "refused";
    } else {
      ++s.marker_utterances;
      s.correct += x.outcome == x.truth;
      s.refused += x.outcome == "refused";
      s.wrong += x.outcome != x.truth && x.outcome != "refused";
    }
  }
  return s;
}

std::string ConfusionMatrix(const std::vector<Scored>& scored,
                            const std::vector<route::NamedPlace>& places) {
  std::vector<std::string> rows, columns;
  for (const auto& p : places) rows.push_back(p.name);
  columns = rows;
  rows.push_back("(none)");
  columns.push_back("refused");
  std::map<std::pair<std::string, std::string>, int> count;
  for (const Scored& s : scored) ++count[{s.truth, s.outcome}];
  std::string text;
  char cell[64];
  std::snprintf(cell, sizeof cell, "%-14s", "said \\ routed");
  text += cell;
  for (const std::string& c : columns) {
    std::snprintf(cell, sizeof cell, " %11s", c.c_str());
    text += cell;
  }
  text += "\n";
  for (const std::string& r : rows) {
    std::snprintf(cell, sizeof cell, "%-14s", r.c_str());
    text += cell;
    for (const std::string& c : columns) {
      std::snprintf(cell, sizeof cell, " %11d", count[{r, c}]);
      text += cell;
    }
    text += "\n";
  }
  return text;
}

std::string Listing(const std::vector<Utterance>& corpus, const std::vector<Decoded>& decoded,
                    const std::vector<route::NamedPlace>& places,
                    const route::VoiceOptions& options) {
  std::string text;
  for (size_t i = 0; i < corpus.size(); ++i) {
    const Utterance& u = corpus[i];
    const route::Recognition& h = decoded[i].heard;
    const std::string best =
        !h.nbest.empty() && h.nbest[0].decoded ? places[h.nbest[0].place].name : "-";
    char line[512];
    std::snprintf(line, sizeof line,
                  "%-8s %-14s gap %7.2f margin %7.2f  said %-10s best %-10s \"%s\"  [%s %d wpm "
                  "%d Hz %s] heard \"%s\"\n",
                  u.id.c_str(), route::VerdictName(route::Judge(h, options)), h.gap(),
                  std::min(h.margin(), 999.0), u.marker.empty() ? "(none)" : u.marker.c_str(),
                  best.c_str(), u.text.c_str(), u.voice.c_str(), u.speed_wpm, u.source_rate_hz,
                  u.noise.c_str(), h.nbest.empty() ? "" : h.nbest[0].text.c_str());
    text += line;
  }
  return text;
}

}  // namespace strata::voice_test
