#pragma once
// Decoding a voice corpus and scoring it: shared by voice_test (the test set) and
// choose_thresholds (the development set).
#include <filesystem>
#include <string>
#include <vector>

#include "stages/route/voice.h"
#include "tests/voice/corpus.h"

namespace strata::voice_test {

struct Decoded {
  route::Recognition heard;
  double cpu_seconds = 0.0;  // thread CPU time of Recognize
};

// Decodes every WAV with the markers' grammars on at most `threads` threads (one Recognizer
// each); results in the corpus order, the same for any thread count.
std::vector<Decoded> DecodeAll(const std::vector<std::filesystem::path>& wavs,
                               const std::vector<route::NamedPlace>& places,
                               const route::VoiceOptions& options, int threads);

// The outcome of one utterance: the marker name routed to, or "refused".
struct Scored {
  std::string truth;    // the marker meant, or "(none)"
  std::string outcome;  // a marker name, or "refused"
  route::Verdict verdict = route::Verdict::kAccepted;
};
Scored Score(const Utterance& u, const route::Recognition& heard,
             const std::vector<route::NamedPlace>& places, const route::VoiceOptions& options);

struct Summary {
  int marker_utterances = 0, correct = 0, wrong = 0, refused = 0;
  int other_utterances = 0, other_refused = 0;
};
Summary Summarise(const std::vector<Scored>& scored);

// Rows: the marker meant (and "(none)"); columns: the marker routed to, then "refused".
std::string ConfusionMatrix(const std::vector<Scored>& scored,
                            const std::vector<route::NamedPlace>& places);

// One line per utterance: id, verdict, gap, margin, truth, best guess, text, condition.
std::string Listing(const std::vector<Utterance>& corpus, const std::vector<Decoded>& decoded,
                    const std::vector<route::NamedPlace>& places,
                    const route::VoiceOptions& options);

}  // namespace strata::voice_test
