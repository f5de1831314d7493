// Spoken destinations on the ward (issue 20): the test set of tests/voice/corpus.h decoded and
// routed with the thresholds chosen on the development set (the VoiceOptions defaults), the
// command line's n-best in path.json, --confirm, and recordings of the wrong kind.
#include <gtest/gtest.h>

#include <cstdio>
#include <map>
#include <set>

#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "stages/route/route.h"
#include "tests/support/testing.h"
#include "tests/voice/corpus.h"
#include "tests/voice/evaluate.h"
#include "tests/voice/thresholds.h"

namespace strata::voice_test {
namespace {
namespace fs = std::filesystem;

std::string Quote(const fs::path& p) { return "'" + p.string() + "'"; }

fs::path Speak(const fs::path& wav, const std::string& text, const std::string& voice = "en-us",
               int rate = 22050, const std::string& noise = "none") {
  const auto r = testing::RunCommand(Quote(testing::SourceDir() / "tests/voice/speak.sh") + " " +
                                     Quote(wav) + " " + voice + " 175 " + std::to_string(rate) +
                                     " " + noise + " '" + text + "' 2>&1");
  if (r.exit_code != 0) throw Error("speak.sh failed: " + r.output);
  return wav;
}

class VoiceWard : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!HaveSpeechTools()) GTEST_SKIP() << "espeak-ng or sox missing (tools/install-deps.sh)";
    if (!fs::exists(testing::ToolPath("sim"))) GTEST_SKIP() << "strata-sim not built";
    dir_ = testing::ScratchDir();
    bundle_ = MakeWardBundle(dir_);
    map_ = route::LoadMap(bundle_, false);
  }
  std::string Tool() const { return Quote(testing::ToolPath("route")) + " " + Quote(bundle_); }
  fs::path dir_, bundle_;
  route::Map map_;
};

TEST(VoiceCorpus, BothSetsCoverPhrasingsVoicesSpeedsRatesAndNoise) {
  const auto places = WardPlaces(testing::SourceDir());
  ASSERT_EQ(places.size(), 5u);
  std::set<std::string> dev_phrasings, dev_texts, dev_voices;
  std::set<int> dev_speeds;
  for (Set set : {Set::kDevelopment, Set::kTest}) {
    const auto corpus = MakeCorpus(set, places);
    std::map<std::string, std::set<std::string>> phrasings;
    std::set<std::string> voices, ids;
    std::set<int> speeds, rates;
    std::set<std::string> noises;
    int others = 0;
    for (const Utterance& u : corpus) {
      ids.insert(u.id);
      voices.insert(u.voice);
      speeds.insert(u.speed_wpm);
      rates.insert(u.source_rate_hz);
      noises.insert(u.noise);
      if (u.marker.empty()) {
        ++others;
      } else {
        phrasings[u.marker].insert(u.phrasing);
      }
      if (set == Set::kDevelopment) {
        dev_phrasings.insert(u.phrasing);
        dev_texts.insert(u.text);
        dev_voices.insert(u.voice);
        dev_speeds.insert(u.speed_wpm);
      } else {
        // No test recording shares its sentence, voice or speed with a development one, so no
        // phrasing x voice x speed x noise combination is in both sets.
        EXPECT_EQ(dev_voices.count(u.voice), 0u) << "voice in both sets: " << u.voice;
        EXPECT_EQ(dev_speeds.count(u.speed_wpm), 0u) << "speed in both sets: " << u.speed_wpm;
        EXPECT_EQ(dev_texts.count(u.text), 0u) << "in both sets: " << u.text;
        if (!u.marker.empty()) {
          EXPECT_EQ(dev_phrasings.count(u.phrasing), 0u) << u.phrasing;
        }
      }
    }
    EXPECT_EQ(ids.size(), corpus.size());
    EXPECT_GE(corpus.size(), 100u);
    EXPECT_GE(others, 20);
    for (const auto& p : places) EXPECT_GE(phrasings[p.name].size(), 8u) << p.name;
    EXPECT_GE(voices.size(), 4u);
    int male = 0, female = 0;
    for (const std::string& v : voices) {
      male += v.find("+m") != std::string::npos;
      female += v.find("+f") != std::string::npos;
    }
    EXPECT_GE(male, 2);
    EXPECT_GE(female, 2);
    EXPECT_EQ(speeds.size(), 2u);
    EXPECT_EQ(rates, (std::set<int>{22050, 44100, 48000}));
    EXPECT_EQ(noises.count("none"), 1u);
    EXPECT_GE(noises.size(), 2u);
  }
}

// The scores of an utterance do not depend on what the decoder heard before: each decode starts
// the front end's noise estimate afresh (a noisy recording first, then a clean one, then the
// noisy one again, against a Recognizer that heard nothing).
TEST(VoiceRecognizer, ScoresDoNotDependOnWhatWasDecodedBefore) {
  if (!HaveSpeechTools()) GTEST_SKIP() << "espeak-ng or sox missing (tools/install-deps.sh)";
  const fs::path dir = testing::ScratchDir();
  const auto places = WardPlaces(testing::SourceDir());
  const route::VoiceOptions options;
  const route::Pcm16 noisy = route::ReadCommandWav(
      Speak(dir / "noisy.wav", "take me to the fox robot", "en-gb+m1", 48000, "brownnoise"),
      options.max_seconds);
  const route::Pcm16 clean = route::ReadCommandWav(
      Speak(dir / "clean.wav", "go to the robot fish please", "en-us+f4"), options.max_seconds);
  route::Recognizer fresh(places, options), used(places, options);
  const route::Recognition first = fresh.Recognize(noisy);
  used.Recognize(noisy);
  used.Recognize(clean);
  const route::Recognition again = used.Recognize(noisy);
  ASSERT_EQ(first.nbest.size(), again.nbest.size());
  for (size_t i = 0; i < first.nbest.size(); ++i) {
    EXPECT_EQ(first.nbest[i].place, again.nbest[i].place) << i;
    EXPECT_EQ(first.nbest[i].score, again.nbest[i].score) << i;
    EXPECT_EQ(first.nbest[i].text, again.nbest[i].text) << i;
  }
  EXPECT_EQ(first.garbage_score, again.garbage_score);
  EXPECT_EQ(first.gap(), again.gap());
}

// The threshold chooser on hand-made items: every bad item refused, the most good ones
// accepted, each threshold halfway to the nearest bad item it keeps out; a bad item whose front
// ends disagree (margin -kNotMeasured) or that heard no candidate (gap kNotMeasured) is kept
// out by any threshold and pulls neither halfway to itself.
TEST(VoiceThresholds, HalfwayToTheNearestBadItemNeverToAStandIn) {
  using voice_test::Item;
  const std::vector<Item> measured = {
      {5.0, 3.0, true}, {8.0, 2.0, true}, {20.0, 4.0, false}, {6.0, 1.0, false}};
  const voice_test::Thresholds t = voice_test::ChooseThresholds(measured);
  EXPECT_EQ(t.accepted_good, 2);
  EXPECT_DOUBLE_EQ(t.max_gap_per_frame, 14.0);    // halfway from 8 to the bad 20
  EXPECT_DOUBLE_EQ(t.min_margin_per_frame, 1.5);  // halfway from 2 to the bad 1

  const std::vector<Item> stand_ins = {{5.0, 3.0, true},
                                       {8.0, 2.0, true},
                                       {route::kNotMeasured, 4.0, false},
                                       {6.0, -route::kNotMeasured, false}};
  const voice_test::Thresholds u = voice_test::ChooseThresholds(stand_ins);
  EXPECT_EQ(u.accepted_good, 2);
  EXPECT_DOUBLE_EQ(u.max_gap_per_frame, 8.0);     // no measured bad gap beyond: stays
  EXPECT_DOUBLE_EQ(u.min_margin_per_frame, 1.0);  // no measured bad margin below: half of 2
}

// cmudict is American: a marker's words also get the vowels of other accents (every
// combination), the lead's words keep cmudict's readings.
TEST(VoiceGrammar, MarkerWordsGetTheVowelsOfOtherAccents) {
  const route::Recognizer recognizer({{"Baxter", {}}, {"Robot dog", {"dog"}}}, {});
  const std::string& d = recognizer.dictionary();
  for (const char* line :
       {"d_baxter B AE K S T ER\n", "d_baxter(2) B AA K S T ER\n", "d_baxter(3) B AE K S T AH\n",
        "d_baxter(4) B AA K S T AH\n", "d_dog D AO G\n", "d_dog(2) D AA G\n",
        "d_robot R OW B AA T\n", "d_robot(2) R OW B AO T\n", "d_robot(3) R OW B AH T\n"}) {
    EXPECT_NE(d.find(line), std::string::npos) << line << " not in\n" << d;
  }
  EXPECT_EQ(d.find("d_baxter(5)"), std::string::npos) << d;
  EXPECT_EQ(d.find("d_robot(4)"), std::string::npos) << d;
  EXPECT_NE(d.find("\ngo G OW\n"), std::string::npos) << d;
  EXPECT_EQ(d.find("\ngo(2)"), std::string::npos) << d;
}

// The commands of the report that opened issue 20, in espeak-ng's default voice: "go to the
// baxter" went to the Robot dog, "go to baxter" and "robot fish" were refused. None may go to
// another marker than the one named (a refusal is printed: this recogniser refuses some).
TEST_F(VoiceWard, TheReportsCommandsGoWhereTheySayOrAreRefused) {
  const route::Options options;
  const planning::Costmap costmap = route::MakeCostmap(map_, options);
  route::Recognizer recognizer(map_.places, options.speech);
  const std::vector<std::pair<std::string, std::string>> commands = {
      {"go to the robot dog", "Robot dog"},
      {"take me to the robot dog", "Robot dog"},
      {"navigate to the fly robot", "Fly robot"},
      {"please go to the fish robot", "Robot fish"},
      {"go to baxter", "Baxter"},
      {"robot fish", "Robot fish"},
      {"go to the baxter", "Baxter"}};
  for (size_t i = 0; i < commands.size(); ++i) {
    const fs::path wav =
        Speak(dir_ / ("report" + std::to_string(i) + ".wav"), commands[i].first, "en");
    route::Options o = options;
    o.voice = wav;
    const route::Recognition heard =
        recognizer.Recognize(route::ReadCommandWav(wav, o.speech.max_seconds));
    const std::string got = testing::ErrorMessage([&] {
      EXPECT_EQ(route::PlanRoute(map_, costmap, o, &heard).marker_name, commands[i].second)
          << commands[i].first;
    });
    if (!got.empty()) {  // refused: as ambiguous or not on the map, with the best guesses
      EXPECT_TRUE(got.find("say the full name") != std::string::npos ||
                  got.find("best guesses: '") != std::string::npos)
          << got;
    }
    std::printf("\"%s\" -> gap %.2f margin %.2f: %s\n", commands[i].first.c_str(), heard.gap(),
                std::min(heard.margin(), 999.0), got.empty() ? "routed" : got.c_str());
  }
}

TEST_F(VoiceWard, PathJsonHoldsTheNBestAndARefusalNamesTheBestGuessesAndWritesNothing) {
  const fs::path wav = Speak(dir_ / "dog.wav", "take me to the robot dog");
  const auto ok = testing::RunCommand(Tool() + " --voice " + Quote(wav) + " --out " +
                                      Quote(dir_ / "out") + " 2>&1");
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  const Json path = ReadJsonFile(dir_ / "out" / "path.json");
  EXPECT_EQ(path["destination"]["source"], "voice");
  EXPECT_EQ(path["destination"]["marker"]["name"], "Robot dog");
  EXPECT_EQ(path["destination"]["marker"]["match"], "voice");
  EXPECT_EQ(path["destination"]["recognised_text"], "take me to the robot dog");
  const Json& voice = path["destination"]["voice"];
  ASSERT_EQ(voice["nbest"].size(), 5u) << voice.dump();
  EXPECT_EQ(voice["nbest"][0]["marker"], "Robot dog");
  for (size_t i = 1; i < voice["nbest"].size(); ++i) {
    EXPECT_LE(voice["nbest"][i]["score"].get<double>(),
              voice["nbest"][i - 1]["score"].get<double>());
  }
  EXPECT_EQ(voice["verdict"], "accepted");
  EXPECT_LE(voice["gap_per_frame"].get<double>(), voice["max_gap_per_frame"].get<double>());
  EXPECT_GE(voice["margin_per_frame"].get<double>(), voice["min_margin_per_frame"].get<double>());
  EXPECT_GT(voice["destination_frames"].get<int>(), 10);

  for (const char* text : {"what time is it", "go to the kitchen sink"}) {
    const fs::path other = Speak(dir_ / "other.wav", text);
    const auto refused = testing::RunCommand(Tool() + " --voice " + Quote(other) + " --out " +
                                             Quote(dir_ / "refused") + " 2>&1");
    EXPECT_EQ(refused.exit_code, 1) << text << ": " << refused.output;
    EXPECT_NE(refused.output.find("other.wav: does not sound like a destination on this map"),
              std::string::npos)
        << refused.output;
    EXPECT_NE(refused.output.find("best guesses: '"), std::string::npos) << refused.output;
    EXPECT_FALSE(fs::exists(dir_ / "refused" / "path.json"));
  }
}

TEST_F(VoiceWard, ConfirmPrintsTheBestGuessAndWaitsForYesOrNo) {
  const fs::path wav = Speak(dir_ / "fox.wav", "please take me to the fox robot");
  const std::string voice = Tool() + " --voice " + Quote(wav) + " --confirm";
  auto run = [&](const std::string& input, const std::string& extra, const std::string& out) {
    return testing::RunCommand(input + " | " + voice + extra + " --out " + Quote(dir_ / out) +
                               " 2>&1");
  };
  const auto yes = run("echo yes", "", "yes");
  EXPECT_EQ(yes.exit_code, 0) << yes.output;
  EXPECT_NE(yes.output.find("heard \"please take me to the fox robot\": The fox robot? [yes/no]"),
            std::string::npos)
      << yes.output;
  EXPECT_TRUE(fs::exists(dir_ / "yes" / "path.json"));
  const auto no = run("echo no", "", "no");
  EXPECT_EQ(no.exit_code, 1) << no.output;
  EXPECT_NE(no.output.find("'Fox robot' not confirmed"), std::string::npos) << no.output;
  EXPECT_FALSE(fs::exists(dir_ / "no" / "path.json"));
  const auto nothing = run("true", "", "nothing");
  EXPECT_EQ(nothing.exit_code, 1) << nothing.output;
  EXPECT_NE(nothing.output.find("no answer"), std::string::npos) << nothing.output;
  EXPECT_FALSE(fs::exists(dir_ / "nothing" / "path.json"));
  const auto maybe = run("echo maybe", "", "maybe");
  EXPECT_EQ(maybe.exit_code, 1) << maybe.output;
  EXPECT_NE(maybe.output.find("neither yes nor no"), std::string::npos) << maybe.output;
  // Spoken answers, in a second WAV.
  const fs::path said_yes = Speak(dir_ / "yes.wav", "yes", "en-gb+f2");
  const fs::path said_no = Speak(dir_ / "no.wav", "no thanks", "en-us+m3", 44100, "pinknoise");
  const fs::path said_other = Speak(dir_ / "other.wav", "what time is it", "en-us+m3");
  const auto spoken_yes = run("true", " --confirm-voice " + Quote(said_yes), "spoken_yes");
  EXPECT_EQ(spoken_yes.exit_code, 0) << spoken_yes.output;
  EXPECT_TRUE(spoken_yes.output.find("heard \"yes\"") != std::string::npos ||
              spoken_yes.output.find("heard \"yeah\"") != std::string::npos)
      << spoken_yes.output;
  const auto spoken_no = run("true", " --confirm-voice " + Quote(said_no), "spoken_no");
  EXPECT_EQ(spoken_no.exit_code, 1) << spoken_no.output;
  EXPECT_NE(spoken_no.output.find("not confirmed"), std::string::npos) << spoken_no.output;
  EXPECT_FALSE(fs::exists(dir_ / "spoken_no" / "path.json"));
  const auto spoken_other = run("true", " --confirm-voice " + Quote(said_other), "spoken_other");
  EXPECT_EQ(spoken_other.exit_code, 1) << spoken_other.output;
  EXPECT_FALSE(fs::exists(dir_ / "spoken_other" / "path.json"));
  const auto usage = testing::RunCommand(Tool() + " --voice " + Quote(wav) + " --confirm-voice " +
                                         Quote(said_yes) + " --out " + Quote(dir_ / "u") + " 2>&1");
  EXPECT_EQ(usage.exit_code, 2) << usage.output;
}

// Recordings of the wrong kind, made by sox from a spoken command: each is a clear error naming
// the file and the byte offset, exit 1, nothing written; long ones are refused from the header
// (the hour of silence is never read: the tool's peak memory stays far below the file's size).
TEST_F(VoiceWard, WrongFormatsAndLongRecordingsAreClearErrors) {
  const fs::path wav = Speak(dir_ / "cmd.wav", "take me to the robot dog");
  auto sox = [&](const std::string& args) {
    const auto r = testing::RunCommand("sox -R -D " + args + " 2>&1");
    ASSERT_EQ(r.exit_code, 0) << args << ": " << r.output;
  };
  sox(Quote(wav) + " -c 2 " + Quote(dir_ / "stereo.wav"));
  sox(Quote(wav) + " -b 8 " + Quote(dir_ / "eight_bit.wav"));
  sox(Quote(wav) + " -r 8000 " + Quote(dir_ / "eight_khz.wav"));
  sox(Quote(wav) + " -r 44100 " + Quote(dir_ / "cd_rate.wav"));
  sox("-n -r 16000 -c 1 -b 16 " + Quote(dir_ / "hour.wav") + " trim 0 3600");
  sox(Quote(wav) + " " + Quote(dir_ / "ten_minutes.wav") + " pad 0 598");
  sox("-n -r 16000 -c 1 -b 16 " + Quote(dir_ / "silence.wav") + " trim 0 2");
  const std::string bytes = ReadFileText(wav);
  WriteFileAtomic(dir_ / "truncated.wav", bytes.substr(0, bytes.size() / 2));
  WriteFileAtomic(dir_ / "text.wav", std::string("go to the robot dog\n"));
  WriteFileAtomic(dir_ / "empty.wav", std::string());
  struct Case {
    const char* file;
    const char* where;    // what follows the file name
    const char* message;  // and then
  };
  const std::vector<Case> cases = {
      {"stereo.wav", ": offset 22: ", "2 channels, expected 1 (mono)"},
      {"eight_bit.wav", ": offset 34: ", "8 bits per sample, expected 16"},
      {"eight_khz.wav", ": offset 24: ", "sample rate 8000 Hz, expected 16000 Hz"},
      {"cd_rate.wav", ": offset 24: ", "sample rate 44100 Hz"},
      {"hour.wav", ": offset 40: ",
       "data chunk of 115200000 bytes is 3600.0 s of audio; a spoken command is at most 30.0 s"},
      {"ten_minutes.wav", ": offset 40: ", "data chunk of "},
      {"truncated.wav", ": offset 40: ", "truncated: the data chunk holds"},
      {"text.wav", ": offset 0: ", "starts with 'go t', expected a RIFF/WAVE file"},
      {"empty.wav", ": offset 0: ", "empty file"},
      {"silence.wav", ": ", "no speech (RMS amplitude"},
  };
  auto peak_kb = [](const std::string& output) {
    const size_t at = output.find("peak_rss_kb ");
    return at == std::string::npos ? -1L : std::stol(output.substr(at + 12));
  };
  const std::string timed = "/usr/bin/time -f 'peak_rss_kb %M' " + Tool() + " --voice ";
  // The memory of a command that is decoded and routed, for comparison.
  const auto good =
      testing::RunCommand(timed + Quote(wav) + " --out " + Quote(dir_ / "good") + " 2>&1");
  ASSERT_EQ(good.exit_code, 0) << good.output;
  const long good_kb = peak_kb(good.output);
  for (const Case& c : cases) {
    const fs::path out = dir_ / (std::string("out_") + c.file);
    const auto r =
        testing::RunCommand(timed + Quote(dir_ / c.file) + " --out " + Quote(out) + " 2>&1");
    EXPECT_EQ(r.exit_code, 1) << c.file << ": " << r.output;
    EXPECT_NE(r.output.find(c.file + std::string(c.where) + c.message), std::string::npos)
        << c.file << ": " << r.output;
    EXPECT_FALSE(fs::exists(out / "path.json")) << c.file;
    if (std::string(c.file) == "hour.wav" || std::string(c.file) == "ten_minutes.wav") {
      const long kb = peak_kb(r.output);
      std::printf("%s (%.1f MB): refused at a peak of %.1f MB (a 2 s command routed: %.1f MB)\n",
                  c.file, fs::file_size(dir_ / c.file) / 1e6, kb / 1e3, good_kb / 1e3);
      EXPECT_GT(kb, 0) << r.output;
      EXPECT_LE(kb, good_kb) << c.file;  // nothing of the recording's length is held
    }
  }
  fs::remove(dir_ / "hour.wav");
}

// Names that sound alike, on a map made for it: every pair of markers is told apart or the tool
// asks for the full name (refuses naming both); never the other one.
TEST(VoiceSimilarNames, EachPairToldApartOrTheFullNameAskedFor) {
  if (!HaveSpeechTools()) GTEST_SKIP() << "espeak-ng or sox missing (tools/install-deps.sh)";
  const std::vector<route::NamedPlace> places = {{"Fox robot", {"fox"}},
                                                 {"Box trolley", {"box"}},
                                                 {"Fish tank", {"fish"}},
                                                 {"Dish rack", {"dish"}}};
  const fs::path dir = testing::ScratchDir();
  std::vector<Utterance> corpus;
  const std::vector<std::string> voices = {"en-us+m3", "en-gb+f2", "en-us+f4", "en-gb+m1"};
  for (const auto& p : places) {
    for (const std::string& text : {"go to the " + p.aliases[0], "take me to the " + p.name}) {
      for (size_t v = 0; v < voices.size(); ++v) {
        Utterance u;
        u.id = "similar" + std::to_string(corpus.size());
        u.text = text;
        u.voice = voices[v];
        u.speed_wpm = 160;
        u.source_rate_hz = v % 2 ? 48000 : 22050;
        u.noise = v >= 2 ? "pinknoise" : "none";
        u.marker = p.name;
        corpus.push_back(u);
      }
    }
  }
  const auto wavs = Synthesize(corpus, dir, 2);
  const route::VoiceOptions options;
  const auto decoded = DecodeAll(wavs, places, options, 2);
  std::vector<Scored> scored;
  for (size_t i = 0; i < corpus.size(); ++i) {
    scored.push_back(Score(corpus[i], decoded[i].heard, places, options));
    const auto& h = decoded[i].heard;
    std::printf("%-30s %-9s -> %-14s (%s, gap %.2f margin %.2f, heard \"%s\"; second %s)\n",
                corpus[i].text.c_str(), corpus[i].voice.c_str(), scored.back().outcome.c_str(),
                route::VerdictName(scored.back().verdict), h.gap(), std::min(h.margin(), 999.0),
                h.nbest.empty() ? "" : h.nbest[0].text.c_str(),
                h.nbest.size() > 1 ? places[h.nbest[1].place].name.c_str() : "-");
    if (scored.back().verdict == route::Verdict::kAmbiguous) {
      const std::string message =
          testing::ErrorMessage([&] { route::AcceptedCandidate(h, places, options, wavs[i]); });
      EXPECT_NE(message.find("say the full name"), std::string::npos) << message;
    }
  }
  std::printf("%s", ConfusionMatrix(scored, places).c_str());
  const Summary s = Summarise(scored);
  EXPECT_EQ(s.wrong, 0);
  std::printf("similar names: %d of %d right, %d refused, %d wrong\n", s.correct,
              s.marker_utterances, s.refused, s.wrong);
}

}  // namespace
}  // namespace strata::voice_test
