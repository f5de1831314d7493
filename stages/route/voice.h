#pragma once
// Spoken destinations: a WAV file (16 kHz, mono, 16-bit PCM) recognised with libpocketsphinx and
// Debian's en-us model against a JSGF grammar made from the marker names and aliases:
//
//   public <command> = [please] (go | take me | navigate | drive) to [the] <dest>;
//   <dest> = fox robot | coffee table | ...;
//
// A grammar always returns its closest sentence, even for a word it does not hold, so the
// hypothesis is checked against a garbage model: the same audio decoded by the free phone loop
// (a JSGF loop over the model's phones). An utterance the grammar explains much worse per frame
// than the phone loop does holds words outside the grammar and is refused, as is silence.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "stages/route/destination.h"

namespace strata::route {

struct Pcm16 {
  int sample_rate_hz = 0;
  std::vector<int16_t> samples;
};

// Reads a RIFF/WAVE file and accepts only PCM (format 1), 1 channel, 16 kHz, 16 bits. Any other
// layout is an Error naming the file, the byte offset and what was found and expected.
Pcm16 ReadWav16kMono(const std::filesystem::path& path);

struct VoiceOptions {
  std::filesystem::path model_dir = "/usr/share/pocketsphinx/model/en-us";  // en-us, cmudict
  // Refuse when the grammar's score per frame falls this far below the garbage grammar's
  // (pocketsphinx log units per 10 ms frame). Chosen on espeak-ng commands (voices en-us, en-gb,
  // en-us+f3): with it route_test.cc routes 17 of 18 spoken marker names right and refuses 11 of
  // 12 commands naming words that are not on the map.
  double max_score_gap_per_frame = 1.0;
  double min_speech_rms = 100.0;  // below this RMS amplitude the file is silence
};

struct Recognition {
  std::string text;             // the grammar's hypothesis, e.g. "go to the fox robot"
  std::string destination;      // the <dest> part of it
  double grammar_score = 0.0;   // pocketsphinx path score of the grammar search
  double phone_loop_score = 0;  // path score of the free phone loop
  int frames = 0;               // 10 ms frames decoded
  double score_gap_per_frame() const { return (phone_loop_score - grammar_score) / frames; }
};

// The JSGF grammar for these places (only names whose words are all in the dictionary).
// `skipped` receives the names and aliases left out.
std::string BuildGrammar(const std::vector<NamedPlace>& places,
                         const std::filesystem::path& dictionary,
                         std::vector<std::string>* skipped = nullptr);

// Recognises the command in `audio`. Throws Error (naming `source`) on silence, on an
// utterance the grammar does not explain (an unknown word), and when no grammar can be built.
Recognition RecognizeCommand(const Pcm16& audio, const std::vector<NamedPlace>& places,
                             const VoiceOptions& options, const std::filesystem::path& source,
                             bool check_garbage = true);

}  // namespace strata::route
