#pragma once
// The spoken-destination corpora the project makes itself (issue 20): a development set, on
// which tests/voice/choose_thresholds picks the recogniser's thresholds, and a separate test set,
// on which voice_test asserts. Each names every marker under at least 8 phrasings (different
// phrasings and sentences in the two sets), spoken by 4 espeak-ng voices (2 male, 2 female
// variants; other variants in the test set), at 2 speeds, recorded at 22.05, 44.1 or 48 kHz,
// clean or with noise at 10 dB SNR, resampled to 16 kHz by sox (tests/voice/speak.sh); plus
// 24 utterances that name no marker. Nothing is committed: the audio is made at test time.
#include <filesystem>
#include <string>
#include <vector>

#include "stages/route/destination.h"

namespace strata::voice_test {

enum class Set { kDevelopment, kTest };

struct Utterance {
  std::string id;          // unique within its set, the file stem
  std::string text;        // what is spoken
  std::string voice;       // espeak-ng voice and variant, e.g. "en-us+m3"
  int speed_wpm = 175;     // espeak-ng -s
  int source_rate_hz = 0;  // the recording's rate before the resampling to 16 kHz
  std::string noise;       // "none", or the sox noise mixed at 10 dB SNR ("pinknoise", ...)
  std::string marker;      // the marker meant; empty for an utterance that names none
  std::string phrasing;    // the template, e.g. "could you take me to the {name} please"
};

// The utterances of `set` for these markers (names and aliases as in markers.json).
std::vector<Utterance> MakeCorpus(Set set, const std::vector<route::NamedPlace>& places);

// Writes every utterance as dir/<id>.wav (16 kHz mono 16-bit), on at most `threads` threads;
// returns the paths in the corpus order. Throws strata::Error when espeak-ng or sox fails.
std::vector<std::filesystem::path> Synthesize(const std::vector<Utterance>& corpus,
                                              const std::filesystem::path& dir, int threads);

// The markers of the ward bundle: the objects of examples/ward.json with their aliases, as
// strata-label names them from the object database (examples/objects).
std::vector<route::NamedPlace> WardPlaces(const std::filesystem::path& source_dir);

// The ward as a bundle in dir/bundle: strata-sim's true laser-plane grid and trajectory (a few
// seconds of the route), the objects of examples/ward.json as markers at their true centroids,
// with the names and aliases strata-label gives them. Returns the bundle folder.
std::filesystem::path MakeWardBundle(const std::filesystem::path& dir);

// True when espeak-ng and sox are installed.
bool HaveSpeechTools();

}  // namespace strata::voice_test
