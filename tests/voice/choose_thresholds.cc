// voice_choose_thresholds [--dir DIR] [--threads N] [--reuse] [--test-set]
// Makes the development set (tests/voice/corpus.h), decodes it against the ward's markers and
// prints the two thresholds the rule of thresholds.h picks, with every utterance's measures and
// the confusion matrix under them (--test-set: the test set scored with the committed defaults,
// exit 1 when issue 20's acceptance is not met). The chosen values are the defaults of VoiceOptions
// (stages/route/voice.h); bench/results.voice.txt holds the run they were taken from.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "tests/support/testing.h"
#include "tests/voice/corpus.h"
#include "tests/voice/evaluate.h"
#include "tests/voice/thresholds.h"

namespace {

strata::Json SegmentsJson(const std::vector<strata::route::VoiceSegment>& segments) {
  strata::Json out = strata::Json::array();
  for (const auto& s : segments) out.push_back({s.word, s.start, s.end, s.acoustic});
  return out;
}

// Every front end's recognition with the paths word by word, for trying measures offline.
strata::Json PathsJson(const strata::route::Recognition& r,
                       const std::vector<strata::route::NamedPlace>& places) {
  strata::Json warps = strata::Json::array();
  std::vector<const strata::route::Recognition*> all{&r};
  for (const auto& o : r.other_warps) all.push_back(&o);
  for (const auto* w : all) {
    strata::Json nbest = strata::Json::array();
    for (const auto& c : w->nbest) {
      nbest.push_back({{"marker", places[c.place].name},
                       {"decoded", c.decoded},
                       {"text", c.text},
                       {"term", c.term},
                       {"score", c.score},
                       {"acoustic", c.acoustic},
                       {"sounds_like", c.sounds_like},
                       {"segments", SegmentsJson(c.segments)}});
    }
    warps.push_back({{"frequency_warp", w->frequency_warp},
                     {"frames", w->frames},
                     {"garbage_score", w->garbage_score},
                     {"garbage_acoustic", w->garbage_acoustic},
                     {"garbage_segments", SegmentsJson(w->garbage_segments)},
                     {"nbest", nbest}});
  }
  return warps;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace strata;
  using namespace strata::voice_test;
  std::filesystem::path dir = std::filesystem::temp_directory_path() / "strata-voice-dev";
  int threads = 2;
  bool reuse = false;          // --reuse: decode the WAVs already in DIR (after a first run)
  bool test_set = false;       // --test-set: score the test set with the defaults, choose nothing
  std::filesystem::path dump;  // --dump FILE: every utterance's recognition, one JSON per line
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--reuse") == 0) reuse = true;
    if (std::strcmp(argv[i], "--test-set") == 0) test_set = true;
    if (i + 1 < argc && std::strcmp(argv[i], "--dir") == 0) dir = argv[i + 1];
    if (i + 1 < argc && std::strcmp(argv[i], "--threads") == 0) threads = std::stoi(argv[i + 1]);
    if (i + 1 < argc && std::strcmp(argv[i], "--dump") == 0) dump = argv[i + 1];
  }
  try {
    const auto places = WardPlaces(strata::testing::SourceDir());
    const auto corpus = MakeCorpus(test_set ? Set::kTest : Set::kDevelopment, places);
    std::vector<std::filesystem::path> wavs;
    for (const Utterance& u : corpus) wavs.push_back(dir / (u.id + ".wav"));
    if (!reuse) wavs = Synthesize(corpus, dir, threads);
    route::VoiceOptions defaults;
    if (const char* lw = std::getenv("STRATA_VOICE_GARBAGE_LW")) {
      defaults.garbage_language_weight = std::stod(lw);  // for trying others
    }
    if (const char* warp = std::getenv("STRATA_VOICE_WARP")) {
      defaults.frequency_warp = std::stod(warp);
    }
    if (const char* warp = std::getenv("STRATA_VOICE_SECOND_WARP")) {
      defaults.second_frequency_warp = std::stod(warp);
    }
    const auto decoded = DecodeAll(wavs, places, defaults, threads);
    if (!dump.empty()) {
      std::string lines;
      for (size_t i = 0; i < corpus.size(); ++i) {
        Json j = route::RecognitionJson(decoded[i].heard, places, defaults);
        j["id"] = corpus[i].id;
        j["said"] = corpus[i].marker;
        j["text"] = corpus[i].text;
        j["voice"] = corpus[i].voice;
        j["speed"] = corpus[i].speed_wpm;
        j["noise"] = corpus[i].noise;
        j["rate"] = corpus[i].source_rate_hz;
        j["paths"] = PathsJson(decoded[i].heard, places);
        for (size_t k = 0; k < decoded[i].heard.nbest.size(); ++k) {
          j["nbest"][k]["destination_frames"] = decoded[i].heard.nbest[k].destination_frames;
        }
        lines += j.dump() + "\n";
      }
      WriteFileAtomic(dump, lines);
    }
    std::vector<Item> items;
    for (size_t i = 0; i < corpus.size(); ++i) {
      const auto& h = decoded[i].heard;
      const bool named = !corpus[i].marker.empty();
      const bool best_right = !h.nbest.empty() && h.nbest[0].decoded &&
                              places[h.nbest[0].place].name == corpus[i].marker;
      Item item;
      item.gap = h.gap();
      item.margin = h.margin();
      item.good = named && best_right;
      items.push_back(item);
    }
    Thresholds t = ChooseThresholds(items);
    if (test_set) {
      t.max_gap_per_frame = defaults.max_gap_per_frame;
      t.min_margin_per_frame = defaults.min_margin_per_frame;
    }
    route::VoiceOptions chosen = defaults;
    chosen.max_gap_per_frame = t.max_gap_per_frame;
    chosen.min_margin_per_frame = t.min_margin_per_frame;
    std::printf("%s", Listing(corpus, decoded, places, chosen).c_str());
    std::vector<Scored> scored;
    for (size_t i = 0; i < corpus.size(); ++i) {
      scored.push_back(Score(corpus[i], decoded[i].heard, places, chosen));
    }
    const Summary s = Summarise(scored);
    std::printf("\n%s set: %zu utterances in %s\n%s", test_set ? "test" : "development",
                corpus.size(), dir.c_str(), ConfusionMatrix(scored, places).c_str());
    std::printf("marker utterances %d: correct %d, wrong %d, refused %d; others %d: refused %d\n",
                s.marker_utterances, s.correct, s.wrong, s.refused, s.other_utterances,
                s.other_refused);
    double cpu = 0.0;
    for (const Decoded& d : decoded) cpu += d.cpu_seconds;
    std::printf("recognition CPU %.3f s per utterance\n", cpu / corpus.size());
    std::printf("%s max_gap_per_frame = %.2f\n%s min_margin_per_frame = %.2f\n",
                test_set ? "used" : "chosen", t.max_gap_per_frame, test_set ? "used" : "chosen",
                t.min_margin_per_frame);
    if (test_set) {
      // Issue 20's acceptance: >= 95 % right, none wrong, every utterance naming no marker refused.
      const bool met = s.correct >= 0.95 * s.marker_utterances && s.wrong == 0 &&
                       s.other_refused == s.other_utterances;
      std::printf("issue 20 acceptance (>= 95 %% right, 0 wrong, all others refused): %s\n",
                  met ? "met" : "NOT met");
      return met ? 0 : 1;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "voice_choose_thresholds: %s\n", e.what());
    return 1;
  }
  return 0;
}
