#pragma once
// Spoken destinations, recognised with libpocketsphinx and Debian's en-us model against grammars
// built from the bundle's own marker names and aliases.
//
// One JSGF grammar per marker: the ways people ask for a place around that marker's terms,
//
//   public <command> = [<lead>] [the] <dest> [please];
//   <lead> = [please | ok | okay] [could you | can you | would you | i want to | i need to | ...]
//            [please] (go [over] to | take me [over] to | drive me [over] to | navigate to | ...);
//   <dest> = robot dog | dog | dog robot;         (the name, the aliases, a two-word term reversed)
//
// plus a garbage grammar: a free loop over the model's phones for the whole utterance, decoded
// with a low language weight so that its path follows the audio. Each grammar decodes the whole
// utterance; the path scores rank the markers (the n-best list). Two measures decide:
//   gap    = (phone loop's acoustic score - the best marker's acoustic score) over the frames
//            from the first destination word to the last word after it ("please", "thank you"),
//            per frame: how much better free phones explain the place than the marker's words
//            do. Large for a place not on the map; the lead ("could you take me to") is left
//            out, a misheard lead says nothing about the place.
//   margin = (best path score - second marker's path score) / destination frames: how clearly
//            the best marker beats the runner-up. Small for names that sound alike.
// Two front ends hear the utterance, one without and one with a frequency warp (the speaker's
// vocal tract length): it is accepted only when both hear the same marker, under the greater of
// their gaps and the lesser of their margins. A term one phone away from another marker's term
// ("fish" and "dish") is never taken: the tool asks for the full name.
// The thresholds are chosen on the development set by tests/voice/choose_thresholds
// (tests/voice/README.md) and are the defaults below.
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/manifest.h"
#include "stages/route/destination.h"
#include "stages/route/wav.h"

namespace strata::route {

struct VoiceOptions {
  std::filesystem::path model_dir = "/usr/share/pocketsphinx/model/en-us";  // en-us, cmudict
  // Accept only when gap <= max_gap_per_frame and margin >= min_margin_per_frame (pocketsphinx
  // log units per 10 ms frame). Chosen on the development set by voice_choose_thresholds
  // (tests/voice/README.md; bench/results.voice.txt has its run).
  double max_gap_per_frame = 12.13;
  double min_margin_per_frame = 1.79;
  // Language weight of the phone loop: low, so that its path follows the audio (the markers'
  // grammars keep the model's 6.5).
  double garbage_language_weight = 0.2;
  // Frequency warp of the front end (pocketsphinx -warp_type inverse_linear -warp_params); 1 is
  // none. bench/results.voice.txt has the development set's figures for other warps.
  double frequency_warp = 1.0;
  // A second front end with this warp decodes the utterance too (0: none). It is accepted only
  // when both hear the same marker, under the worse of their two gaps and margins: one warp's
  // confident error is rarely the other's (bench/results.voice.txt: chosen on the development
  // set against single warps and sums of the two).
  double second_frequency_warp = 1.3;
  double min_speech_rms = 100.0;  // below this RMS amplitude the file is silence
  double max_seconds = 30.0;      // longer recordings are refused from the WAV header
};

// One word (or phone, or silence) of a decoded path: its frames and acoustic score.
struct VoiceSegment {
  std::string word;
  int start = 0, end = 0;  // first and last 10 ms frame
  double acoustic = 0.0;
};

// One marker's reading of the utterance.
struct VoiceCandidate {
  size_t place = 0;            // index into the places given to the Recognizer
  bool decoded = false;        // the grammar reached its end state (else no score)
  std::string text;            // the grammar's hypothesis, e.g. "take me to the robot dog"
  std::string term;            // the destination words heard, e.g. "robot dog"
  double score = 0.0;          // pocketsphinx path score (log units)
  double acoustic = 0.0;       // its acoustic part
  double gap_per_frame = 0;    // (garbage score - score) / destination frames of the best
  int destination_frames = 0;  // frames of the destination words in this hypothesis
  // Another place with a term one phone away from `term` (the tool then asks for the full
  // name), or -1.
  int sounds_like = -1;
  std::vector<VoiceSegment> segments;  // the path, word by word
};

// A gap or margin that was not measured: kNotMeasured for a candidate not decoded (its gap) or
// with no second candidate (the margin), -kNotMeasured for front ends that do not hear the same
// best marker (the margin). Any threshold keeps the first and the last out.
inline constexpr double kNotMeasured = 1e9;

// What the recogniser heard; `nbest` holds every marker, best first.
struct Recognition {
  std::vector<VoiceCandidate> nbest;
  double garbage_score = 0.0;     // the phone loop's path score
  double garbage_acoustic = 0.0;  // and its acoustic part
  bool garbage_decoded = false;
  std::vector<VoiceSegment> garbage_segments;  // the phone loop's path
  int frames = 0;                              // 10 ms frames decoded
  int destination_frames = 0;   // of the best candidate (the normaliser of gap and margin)
  double rms = 0.0;             // RMS amplitude of the samples
  double frequency_warp = 1.0;  // of the front end that heard this
  // The same utterance heard by the second front end (VoiceOptions::second_frequency_warp).
  std::vector<Recognition> other_warps;
  // The best candidate's gap_per_frame; the greatest over the front ends.
  double gap() const;
  // (best - second) / destination frames, kNotMeasured when there is no second candidate; the
  // least over the front ends, and -kNotMeasured when they do not hear the same best marker.
  double margin() const;
  // Every front end heard the same best marker.
  bool warps_agree() const;
};

// Why an utterance is refused, or kAccepted.
enum class Verdict { kAccepted, kNoSpeech, kNotUnderstood, kNotOnMap, kAmbiguous };
Verdict Judge(const Recognition& r, const VoiceOptions& options);
const char* VerdictName(Verdict v);

// A decoder loaded once with the grammars of a set of places (the markers, or the answers of
// --confirm). Not thread-safe: one per thread.
class Recognizer {
 public:
  enum class Grammar {
    kCommand,  // "take me to the <place>", the place alone, ...
    kAnswer,   // "<place> [please | thanks]" (the yes / no of --confirm)
  };
  Recognizer(const std::vector<NamedPlace>& places, const VoiceOptions& options,
             Grammar grammar = Grammar::kCommand);
  ~Recognizer();
  Recognizer(const Recognizer&) = delete;
  Recognizer& operator=(const Recognizer&) = delete;

  // Decodes `audio` with every marker's grammar and the garbage grammar. Deterministic: the same
  // audio gives the same scores whatever was decoded before and on whichever thread.
  Recognition Recognize(const Pcm16& audio);
  // Names and aliases left out because a word is not in the pronunciation dictionary, or because
  // two markers share the term.
  const std::vector<std::string>& skipped() const { return skipped_; }
  // The grammar of place `i` (the garbage grammar for i == places.size()), for the README/tests.
  const std::string& grammar(size_t i) const { return grammars_.at(i); }
  // The pronunciation dictionary of the grammars' words (cmudict lines).
  const std::string& dictionary() const { return dictionary_; }

 private:
  struct Decoder;
  Recognition Hear(Decoder& decoder, const std::vector<int16_t>& samples) const;
  std::vector<std::unique_ptr<Decoder>> decoders_;  // one per frequency warp
  std::vector<std::string> grammars_;
  std::vector<std::string> skipped_;
  std::string dictionary_;
  std::vector<bool> speakable_;                             // per place: has a term in its grammar
  std::vector<std::map<std::string, size_t>> sounds_like_;  // per place: term -> other place
  VoiceOptions options_;
};

// The accepted candidate of `r`, or an Error naming `source` and the best guesses (what was
// heard, why it was refused, the candidate names for an ambiguous one).
const VoiceCandidate& AcceptedCandidate(const Recognition& r, const std::vector<NamedPlace>& places,
                                        const VoiceOptions& options,
                                        const std::filesystem::path& source);

// The n-best list and the measures, for path.json.
Json RecognitionJson(const Recognition& r, const std::vector<NamedPlace>& places,
                     const VoiceOptions& options);

}  // namespace strata::route
