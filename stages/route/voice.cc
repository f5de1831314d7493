#include "stages/route/voice.h"

#include <pocketsphinx.h>
#include <sphinxbase/jsgf.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include <unistd.h>

#include "common/error.h"
#include "common/file_io.h"

namespace strata::route {
namespace fs = std::filesystem;

namespace {

uint32_t U32(const std::vector<uint8_t>& b, size_t at) {
  return uint32_t{b[at]} | uint32_t{b[at + 1]} << 8 | uint32_t{b[at + 2]} << 16 |
         uint32_t{b[at + 3]} << 24;
}
uint16_t U16(const std::vector<uint8_t>& b, size_t at) {
  return static_cast<uint16_t>(b[at] | b[at + 1] << 8);
}

// Lower-case words of a name, as the dictionary spells them.
std::vector<std::string> SpokenWords(const std::string& text) {
  std::string cleaned;
  for (unsigned char c : text) {
    cleaned.push_back(std::isalnum(c) || c == '\'' ? static_cast<char>(std::tolower(c)) : ' ');
  }
  std::vector<std::string> words;
  std::istringstream in(cleaned);
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

// Word -> its pronunciation lines ("word P R O N", "word(2) P R O N2").
std::map<std::string, std::vector<std::string>> ReadDictionary(const fs::path& dictionary) {
  std::ifstream in(dictionary);
  if (!in) throw ErrorInFile(dictionary, "cannot open the pronunciation dictionary");
  std::map<std::string, std::vector<std::string>> words;
  for (std::string line; std::getline(in, line);) {
    const size_t end = line.find_first_of(" \t(");
    if (end != 0 && end != std::string::npos) words[line.substr(0, end)].push_back(line);
  }
  return words;
}

// The en-us model's phones: a loop over them is the garbage model. (Pocketsphinx's own allphone
// search does the same but took 14 s of CPU for a 1.5 s command here; a JSGF loop takes 0.1 s.)
const std::vector<std::string> kPhones = {
    "AA", "AE", "AH", "AO", "AW", "AY", "B",  "CH", "D", "DH", "EH", "ER", "EY",
    "F",  "G",  "HH", "IH", "IY", "JH", "K",  "L",  "M", "N",  "NG", "OW", "OY",
    "P",  "R",  "S",  "SH", "T",  "TH", "UH", "UW", "V", "W",  "Y",  "Z",  "ZH"};

std::string PhoneLoopGrammar() {
  std::string g =
      "#JSGF V1.0;\ngrammar strata_phones;\npublic <loop> = [please] (go | take me | navigate | "
      "drive) to [the] <phone>+;\n<phone> = ";
  for (size_t i = 0; i < kPhones.size(); ++i) g += (i ? " | phone_" : "phone_") + kPhones[i];
  return g + ";\n";
}

const std::vector<std::string> kCommandWords = {"please",   "go",    "take", "me",
                                                "navigate", "drive", "to",   "the"};

struct DecoderDeleter {
  void operator()(ps_decoder_t* ps) const { ps_free(ps); }
};

struct Pass {
  std::string hyp;
  double score = 0.0;
  int frames = 0;
};

// ps_set_jsgf_string as pocketsphinx does it (the public rule, the configuration's -lw), freeing
// the parsed grammar: Debian 12's pocketsphinx (5prealpha) leaks it (LeakSanitizer in make
// test-asan; fixed upstream in cmusphinx/pocketsphinx#66).
int SetJsgfString(ps_decoder_t* ps, const char* name, const std::string& grammar) {
  jsgf_t* jsgf = jsgf_parse_string(grammar.c_str(), nullptr);
  if (jsgf == nullptr) return -1;
  int result = -1;
  if (jsgf_rule_t* rule = jsgf_get_public_rule(jsgf)) {
    const float lw = static_cast<float>(cmd_ln_float_r(ps_get_config(ps), "-lw"));
    if (fsg_model_t* fsg = jsgf_build_fsg(jsgf, rule, ps_get_logmath(ps), lw)) {
      result = ps_set_fsg(ps, name, fsg);  // the search keeps its own reference
      fsg_model_free(fsg);
    }
  }
  jsgf_grammar_free(jsgf);
  return result;
}

Pass Decode(ps_decoder_t* ps, const char* search, const Pcm16& audio) {
  if (ps_set_search(ps, search) < 0 || ps_start_utt(ps) < 0 ||
      ps_process_raw(ps, audio.samples.data(), audio.samples.size(), FALSE, TRUE) < 0 ||
      ps_end_utt(ps) < 0) {
    throw Error(std::string("pocketsphinx failed to decode with the ") + search + " search");
  }
  Pass pass;
  int32 score = 0;
  const char* hyp = ps_get_hyp(ps, &score);
  pass.hyp = hyp != nullptr ? hyp : "";
  pass.score = score;
  pass.frames = ps_get_n_frames(ps);
  return pass;
}

}  // namespace

Pcm16 ReadWav16kMono(const fs::path& path) {
  const std::vector<uint8_t> b = ReadFileBytes(path, uint64_t{256} << 20);
  if (b.size() < 12 || std::memcmp(b.data(), "RIFF", 4) != 0 ||
      std::memcmp(b.data() + 8, "WAVE", 4) != 0) {
    throw ErrorAtOffset(path, 0, "expected a RIFF/WAVE file (16 kHz mono 16-bit PCM)");
  }
  bool have_format = false;
  Pcm16 out;
  size_t at = 12;
  while (at + 8 <= b.size()) {
    const std::string id(reinterpret_cast<const char*>(b.data() + at), 4);
    const uint32_t size = U32(b, at + 4);
    const size_t body = at + 8;
    if (size > b.size() - body) {
      throw ErrorAtOffset(
          path, at,
          "chunk '" + id + "' of " + std::to_string(size) + " bytes runs past the end of the file");
    }
    if (id == "fmt ") {
      if (size < 16) throw ErrorAtOffset(path, body, "fmt chunk shorter than 16 bytes");
      const uint16_t format = U16(b, body), channels = U16(b, body + 2);
      const uint32_t rate = U32(b, body + 4);
      const uint16_t bits = U16(b, body + 14);
      if (format != 1 && format != 0xFFFE) {
        throw ErrorAtOffset(path, body,
                            "audio format " + std::to_string(format) +
                                ", expected 1 (PCM): convert with sox -e signed");
      }
      if (channels != 1 || rate != 16000 || bits != 16) {
        throw ErrorAtOffset(path, body + 2,
                            std::to_string(channels) + " channel(s), " + std::to_string(rate) +
                                " Hz, " + std::to_string(bits) +
                                " bits; expected 1 channel, 16000 Hz, 16 bits (sox IN -r 16000 "
                                "-c 1 -b 16 OUT.wav)");
      }
      have_format = true;
      out.sample_rate_hz = 16000;
    } else if (id == "data") {
      if (!have_format) throw ErrorAtOffset(path, at, "data chunk before the fmt chunk");
      if (size % 2 != 0) throw ErrorAtOffset(path, at, "odd byte count in 16-bit data");
      out.samples.resize(size / 2);
      for (size_t i = 0; i < out.samples.size(); ++i) {
        out.samples[i] = static_cast<int16_t>(U16(b, body + 2 * i));
      }
      return out;
    }
    at = body + size + (size & 1u);  // chunks are padded to even sizes
  }
  throw ErrorAtOffset(path, b.size(), have_format ? "no data chunk" : "no fmt chunk");
}

namespace {

using Dictionary = std::map<std::string, std::vector<std::string>>;

std::string GrammarFrom(const std::vector<NamedPlace>& places, const Dictionary& known,
                        std::vector<std::string>* skipped, std::set<std::string>* used) {
  std::set<std::string> alternatives;  // sorted and unique: the grammar text is deterministic
  for (const NamedPlace& place : places) {
    std::vector<std::string> terms{place.name};
    terms.insert(terms.end(), place.aliases.begin(), place.aliases.end());
    for (const std::string& term : terms) {
      const std::vector<std::string> words = SpokenWords(term);
      const bool speakable =
          !words.empty() &&
          std::all_of(words.begin(), words.end(), [&](auto& w) { return known.count(w) != 0; });
      if (!speakable) {
        if (skipped != nullptr) skipped->push_back(term);
        continue;
      }
      std::string joined;
      for (const std::string& w : words) {
        joined += (joined.empty() ? "" : " ") + w;
        if (used != nullptr) used->insert(w);
      }
      alternatives.insert(joined);
    }
  }
  if (alternatives.empty()) return "";
  std::string grammar =
      "#JSGF V1.0;\ngrammar strata_route;\npublic <command> = [please] (go | take me | navigate | "
      "drive) to [the] <dest>;\n<dest> = ";
  bool first = true;
  for (const std::string& a : alternatives) {
    grammar += (first ? "" : " | ") + a;
    first = false;
  }
  grammar += ";\n";
  return grammar;
}

// A dictionary file holding only the words of the grammar: loading it takes milliseconds where
// the full cmudict takes seconds. Removed when destroyed.
class SmallDictionary {
 public:
  SmallDictionary(const Dictionary& known, const std::set<std::string>& words) {
    static int counter = 0;
    path_ = fs::temp_directory_path() / ("strata-route-" + std::to_string(::getpid()) + "-" +
                                         std::to_string(counter++) + ".dict");
    std::string text;
    std::set<std::string> all = words;
    all.insert(kCommandWords.begin(), kCommandWords.end());
    for (const std::string& w : all) {
      for (const std::string& line : known.at(w)) text += line + "\n";
    }
    for (const std::string& p : kPhones) text += "phone_" + p + " " + p + "\n";
    WriteFileAtomic(path_, text);
  }
  ~SmallDictionary() {
    std::error_code ec;
    fs::remove(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

}  // namespace

std::string BuildGrammar(const std::vector<NamedPlace>& places, const fs::path& dictionary,
                         std::vector<std::string>* skipped) {
  return GrammarFrom(places, ReadDictionary(dictionary), skipped, nullptr);
}

Recognition RecognizeCommand(const Pcm16& audio, const std::vector<NamedPlace>& places,
                             const VoiceOptions& options, const fs::path& source,
                             bool check_garbage) {
  const fs::path hmm = options.model_dir / "en-us";
  const fs::path dict = options.model_dir / "cmudict-en-us.dict";
  for (const fs::path& p : {hmm, dict}) {
    if (!fs::exists(p)) {
      throw Error("speech model file " + p.string() +
                  " is missing: install pocketsphinx-en-us (tools/install-deps.sh)");
    }
  }
  double sum_sq = 0.0;
  for (int16_t s : audio.samples) sum_sq += double(s) * s;
  const double rms = audio.samples.empty() ? 0.0 : std::sqrt(sum_sq / audio.samples.size());
  if (rms < options.min_speech_rms) {
    throw ErrorInFile(source, "no speech (RMS amplitude " + std::to_string(rms) + " < " +
                                  std::to_string(options.min_speech_rms) +
                                  "): say \"go to the <destination>\"");
  }
  std::vector<std::string> skipped;
  std::set<std::string> used;
  const Dictionary known = ReadDictionary(dict);
  const std::string grammar = GrammarFrom(places, known, &skipped, &used);
  if (grammar.empty()) {
    throw Error("no marker name can be spoken: none has all its words in " + dict.string());
  }
  const SmallDictionary small(known, used);
  // -dither: 1/2-bit noise against exact digital silence (synthesised or trimmed files), whose
  // zero energy otherwise derails the features; a fixed seed keeps results reproducible.
  cmd_ln_t* config =
      cmd_ln_init(nullptr, ps_args(), TRUE, "-hmm", hmm.c_str(), "-dict", small.path().c_str(),
                  "-dither", "yes", "-seed", "1", "-logfn", "/dev/null", nullptr);
  if (config == nullptr) throw Error("pocketsphinx: cannot create the configuration");
  std::unique_ptr<ps_decoder_t, DecoderDeleter> ps(ps_init(config));
  cmd_ln_free_r(config);
  if (!ps) throw Error("pocketsphinx: cannot load the model in " + options.model_dir.string());
  if (SetJsgfString(ps.get(), "command", grammar) < 0) {
    throw Error("pocketsphinx refused the destination grammar:\n" + grammar);
  }
  if (SetJsgfString(ps.get(), "phones", PhoneLoopGrammar()) < 0) {
    throw Error("pocketsphinx refused the phone loop grammar");
  }
  const Pass command = Decode(ps.get(), "command", audio);
  Recognition r;
  r.text = command.hyp;
  r.grammar_score = command.score;
  r.frames = command.frames;
  if (r.text.empty()) {
    throw ErrorInFile(source,
                      "no command recognised (silence, noise, or a destination not on the map): "
                      "say \"go to the <destination>\"");
  }
  const size_t to = r.text.find(" to ");
  r.destination = to == std::string::npos ? r.text : r.text.substr(to + 4);
  if (r.destination.rfind("the ", 0) == 0) r.destination = r.destination.substr(4);
  const Pass loop = Decode(ps.get(), "phones", audio);
  r.phone_loop_score = loop.score;
  if (check_garbage && r.frames > 0 && r.score_gap_per_frame() > options.max_score_gap_per_frame) {
    throw ErrorInFile(source, "the command does not sound like a known destination (best guess \"" +
                                  r.text + "\", score gap " +
                                  std::to_string(r.score_gap_per_frame()) + " per frame > " +
                                  std::to_string(options.max_score_gap_per_frame) + ")");
  }
  return r;
}

}  // namespace strata::route
