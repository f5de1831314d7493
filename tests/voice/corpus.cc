#include "tests/voice/corpus.h"

#include <array>
#include <atomic>
#include <cstdio>
#include <mutex>
#include <set>
#include <thread>

#include "common/error.h"
#include "common/manifest.h"
#include "formats/markers/markers.h"
#include "tests/support/testing.h"

namespace strata::voice_test {
namespace fs = std::filesystem;

namespace {

struct Condition {
  std::string voice;
  int speed_wpm;
  int rate_hz;
  std::string noise;
};

// The phrasings: {name} the marker's name, {alias} one of its aliases (cycling), {rev} a
// two-word term in the other order. The two sets share no template.
const std::vector<std::string> kDevPhrasings = {
    "{name}",
    "go to the {name}",
    "take me to the {alias}",
    "please go to {name}",
    "could you take me to the {name} please",
    "i want to go to the {rev}",
    "drive me over to the {name}",
    "navigate to the {alias}",
    "can you bring me to the {name}",
    "i need to go to the {alias} please",
};
const std::vector<std::string> kTestPhrasings = {
    "{alias}",
    "go to {name}",
    "please take me to the {name}",
    "i want to go to the {name}",
    "drive me over to the {alias} please",
    "could you go to the {rev}",
    "i would like to go to the {name}",
    "take me to the {name}",
    "would you please navigate to the {name}",
    "let's go to the {alias}",
};

// Utterances that name no marker of the ward (its rooms are not markers: the bundle's markers
// are the objects strata-label recognised).
const std::vector<std::string> kDevOthers = {
    "what time is it",
    "turn on the light",
    "i am hungry",
    "call the nurse",
    "go to the elevator",
    "take me to the garden",
    "where is the exit",
    "stop",
    "open the door",
    "take me home",
    "go to the bathroom sink",
    "drive me to the parking lot",
    "hello there",
    "thank you very much",
    "go to the window",
    "i want to go to the chapel",
    "navigate to the pharmacy",
    "how are you",
    "take me to the reception",
    "could you take me to the cafeteria",
    "go to the dining hall",
    "bring me to the lift",
    "what is the weather like",
    "turn left",
};
const std::vector<std::string> kTestOthers = {
    "go to the kitchen sink",
    "what day is it today",
    "please switch off the lights",
    "go to the front desk",
    "take me to the emergency room",
    "where is my room",
    "i would like a glass of water",
    "drive me to the car park",
    "navigate to the staircase",
    "could you call my doctor",
    "go to the television",
    "take me to the laundry",
    "i want to go outside",
    "good morning",
    "go to the nurse station",
    "bring me to the gift shop",
    "wait here",
    "go back",
    "how far is it",
    "take me to the radiology department",
    "can you help me",
    "let's go to the balcony",
    "go to the main entrance",
    "please take me to the lobby",
};

// Voices (espeak-ng language + variant): two male, two female in each set, other variants in
// the test set; speeds in words per minute.
const std::array<std::string, 4> kDevVoices = {"en-us+m3", "en-gb+f2", "en-us+f4", "en-gb+m1"};
const std::array<std::string, 4> kTestVoices = {"en-us+m7", "en-gb+f3", "en-us+f1", "en-gb+m2"};
const std::array<int, 2> kDevSpeeds = {140, 185};
const std::array<int, 2> kTestSpeeds = {150, 195};
const std::array<int, 3> kRates = {22050, 44100, 48000};
const std::array<const char*, 3> kNoises = {"pinknoise", "whitenoise", "brownnoise"};

// The k-th recording condition: the voice cycles fastest, then the speed; the rate cycles over 3
// and clean / noisy alternates every 8, so each marker's phrasings meet every voice, speed, rate
// and both clean and noisy recordings.
Condition ConditionOf(Set set, size_t k) {
  const auto& voices = set == Set::kDevelopment ? kDevVoices : kTestVoices;
  const auto& speeds = set == Set::kDevelopment ? kDevSpeeds : kTestSpeeds;
  const bool noisy = (k / 8 + k) % 2 == 1;
  return {voices[k % 4], speeds[(k / 4) % 2], kRates[k % 3], noisy ? kNoises[(k / 2) % 3] : "none"};
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::vector<std::string> Words(const std::string& s) {
  std::vector<std::string> words;
  size_t at = 0;
  while (at < s.size()) {
    const size_t end = s.find(' ', at);
    const std::string w = s.substr(at, end == std::string::npos ? std::string::npos : end - at);
    if (!w.empty()) words.push_back(w);
    if (end == std::string::npos) break;
    at = end + 1;
  }
  return words;
}

std::string WithoutArticle(const std::string& term) {
  std::vector<std::string> w = Words(Lower(term));
  if (w.size() > 1 && (w[0] == "the" || w[0] == "a" || w[0] == "an")) w.erase(w.begin());
  std::string out;
  for (const std::string& x : w) out += (out.empty() ? "" : " ") + x;
  return out;
}

std::string Fill(std::string phrasing, const std::string& key, const std::string& value) {
  const size_t at = phrasing.find(key);
  if (at != std::string::npos) phrasing.replace(at, key.size(), value);
  return phrasing;
}

}  // namespace

std::vector<Utterance> MakeCorpus(Set set, const std::vector<route::NamedPlace>& places) {
  const bool dev = set == Set::kDevelopment;
  const auto& phrasings = dev ? kDevPhrasings : kTestPhrasings;
  std::vector<Utterance> out;
  size_t k = dev ? 0 : 7;  // the sets also start the condition cycle at different places
  for (int repeat = 0; repeat < 2; ++repeat) {
    for (size_t p = 0; p < places.size(); ++p) {
      const std::string name = WithoutArticle(places[p].name);
      std::vector<std::string> aliases;
      for (const std::string& a : places[p].aliases) {
        const std::string t = WithoutArticle(a);
        if (t != name && std::find(aliases.begin(), aliases.end(), t) == aliases.end()) {
          aliases.push_back(t);
        }
      }
      if (aliases.empty()) aliases.push_back(name);
      // The reversed order of the name, else of the first two-word alias, else the name.
      std::string rev = name;
      for (const std::string& t : [&] {
             std::vector<std::string> all{name};
             all.insert(all.end(), aliases.begin(), aliases.end());
             return all;
           }()) {
        const std::vector<std::string> w = Words(t);
        if (w.size() == 2) {
          rev = w[1] + " " + w[0];
          break;
        }
      }
      for (size_t t = 0; t < phrasings.size(); ++t) {
        Utterance u;
        const std::string alias = aliases[(t + repeat) % aliases.size()];
        u.text = Fill(Fill(Fill(phrasings[t], "{name}", name), "{alias}", alias), "{rev}", rev);
        u.phrasing = phrasings[t];
        u.marker = places[p].name;
        const Condition c = ConditionOf(set, k++);
        u.voice = c.voice;
        u.speed_wpm = c.speed_wpm;
        u.source_rate_hz = c.rate_hz;
        u.noise = c.noise;
        out.push_back(u);
      }
    }
  }
  for (const std::string& text : dev ? kDevOthers : kTestOthers) {
    Utterance u;
    u.text = text;
    u.phrasing = "(names no marker)";
    const Condition c = ConditionOf(set, k++);
    u.voice = c.voice;
    u.speed_wpm = c.speed_wpm;
    u.source_rate_hz = c.rate_hz;
    u.noise = c.noise;
    out.push_back(u);
  }
  for (size_t i = 0; i < out.size(); ++i) {
    const std::string number = std::to_string(1000 + i).substr(1);
    out[i].id = (dev ? "dev" : "test") + number;
  }
  return out;
}

std::vector<fs::path> Synthesize(const std::vector<Utterance>& corpus, const fs::path& dir,
                                 int threads) {
  fs::create_directories(dir);
  const fs::path script = testing::SourceDir() / "tests/voice/speak.sh";
  std::vector<fs::path> paths(corpus.size());
  std::vector<std::string> errors(corpus.size());
  std::atomic<size_t> next{0};
  auto work = [&] {
    for (size_t i; (i = next++) < corpus.size();) {
      const Utterance& u = corpus[i];
      paths[i] = dir / (u.id + ".wav");
      const auto r =
          testing::RunCommand(script.string() + " " + paths[i].string() + " " + u.voice + " " +
                              std::to_string(u.speed_wpm) + " " + std::to_string(u.source_rate_hz) +
                              " " + u.noise + " \"" + u.text + "\" 2>&1");
      if (r.exit_code != 0) errors[i] = u.id + " (" + u.text + "): " + r.output;
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::max(1, threads); ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  for (const std::string& e : errors) {
    if (!e.empty()) throw Error("synthesising " + e);
  }
  return paths;
}

std::vector<route::NamedPlace> WardPlaces(const fs::path& source_dir) {
  const Json world = ReadJsonFile(source_dir / "examples/ward.json");
  std::vector<route::NamedPlace> places;
  for (const Json& o : world.at("objects")) {
    places.push_back(
        {o.at("name").get<std::string>(), o.value("aliases", std::vector<std::string>{})});
  }
  return places;
}

fs::path MakeWardBundle(const fs::path& dir) {
  auto quote = [](const fs::path& p) { return "'" + p.string() + "'"; };
  const auto run = testing::RunCommand(
      quote(testing::ToolPath("sim")) + " " + quote(testing::SourceDir() / "examples/ward.json") +
      " --no-rgbd --max-duration 3 --out " + quote(dir / "log") + " 2>&1");
  if (run.exit_code != 0) throw Error("strata-sim failed: " + run.output);
  const fs::path truth = dir / "log" / "truth", bundle = dir / "bundle";
  fs::create_directories(bundle);
  for (const char* f : {"grid.yaml", "grid.pgm", "trajectory.tum"}) {
    fs::copy_file(truth / f, bundle / f, fs::copy_options::overwrite_existing);
  }
  markers::MarkerSet set;
  const Json objects = ReadJsonFile(truth / "objects.json");
  for (const auto& o : objects.at("objects")) {
    markers::Marker m;
    m.name = o.at("name").get<std::string>();
    m.aliases = o.at("aliases").get<std::vector<std::string>>();
    m.position = {o["centroid_m"][0].get<double>(), o["centroid_m"][1].get<double>(),
                  o["centroid_m"][2].get<double>()};
    m.observations = 1;
    set.markers.push_back(m);
  }
  if (set.markers.empty()) throw Error(truth.string() + "/objects.json: no objects");
  markers::WriteMarkers(bundle / "markers.json", set);
  return bundle;
}

bool HaveSpeechTools() {
  return testing::RunCommand("command -v espeak-ng && command -v sox").exit_code == 0;
}

}  // namespace strata::voice_test
