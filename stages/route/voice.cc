#include "stages/route/voice.h"

#include <pocketsphinx.h>
#include <sphinxbase/jsgf.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <unistd.h>

#include "common/error.h"
#include "common/file_io.h"

namespace strata::route {
namespace fs = std::filesystem;

namespace {

// The whitespace-separated tokens of `text` (a name's words, a pronunciation's phones).
std::vector<std::string> Tokens(const std::string& text) {
  std::vector<std::string> tokens;
  std::istringstream in(text);
  for (std::string token; in >> token;) tokens.push_back(token);
  return tokens;
}

// Lower-case words of a name, as the dictionary spells them.
std::vector<std::string> SpokenWords(const std::string& text) {
  std::string cleaned;
  for (unsigned char c : text) {
    cleaned.push_back(std::isalnum(c) || c == '\'' ? static_cast<char>(std::tolower(c)) : ' ');
  }
  return Tokens(cleaned);
}

std::string Join(const std::vector<std::string>& words, const std::string& prefix = "") {
  std::string out;
  for (const std::string& w : words) out += (out.empty() ? "" : " ") + prefix + w;
  return out;
}

// The en-us model's phones: a loop over them is the garbage model. (Pocketsphinx's own allphone
// search does the same, over a hundred times slower than a JSGF loop on a short command.)
const std::vector<std::string> kPhones = {
    "AA", "AE", "AH", "AO", "AW", "AY", "B",  "CH", "D", "DH", "EH", "ER", "EY",
    "F",  "G",  "HH", "IH", "IY", "JH", "K",  "L",  "M", "N",  "NG", "OW", "OY",
    "P",  "R",  "S",  "SH", "T",  "TH", "UH", "UW", "V", "W",  "Y",  "Z",  "ZH"};

// The ways of asking for a place (issue 20's phrasings and their neighbours). Every word must be
// in cmudict ("_" stands for the apostrophe, which JSGF splits words at: i_d is "i'd");
// destination words get a "d_" prefix in the grammars so that their frames can be told from the
// lead's.
constexpr const char* kCommandRules =
    "<lead> = [please | ok | okay] [<ask>] [please] <verb>;\n"
    "<ask> = could you | can you | would you | will you | i want to | i would like to | "
    "i_d like to | i need to | i wanna | let_s | let us;\n"
    "<verb> = go [over] to | take me [over] to | drive me [over] to | drive [over] to | "
    "navigate to | bring me [over] to | get me to | head [over] to | move to | wheel me [over] "
    "to;\n"
    "<tail> = please | thanks | thank you;\n";
constexpr const char* kCommandRule = "public <command> = [<lead>] [the] <dest> [<tail>];\n";
constexpr const char* kAnswerRules = "<tail> = please | thanks | thank you;\n";
constexpr const char* kAnswerRule = "public <command> = <dest> [<tail>];\n";

std::vector<std::string> GrammarWords(const char* rules) {
  std::string text(rules);
  for (char& c : text) {
    if (c == '<' || c == '>' || c == '|' || c == '[' || c == ']' || c == ';' || c == '=' ||
        c == '(' || c == ')') {
      c = ' ';
    }
  }
  std::vector<std::string> words;
  std::istringstream in(text);
  for (std::string w; in >> w;) {
    if (w != "lead" && w != "ask" && w != "verb" && w != "tail" && w != "public" &&
        w != "command" && w != "dest") {
      words.push_back(w);
    }
  }
  return words;
}

// Word -> its pronunciation lines ("word P R O N", "word(2) P R O N2"), for `wanted` words only
// (the whole cmudict is 135k entries; keeping 30 of them loads the decoder in milliseconds).
std::map<std::string, std::vector<std::string>> ReadPronunciations(
    const fs::path& dictionary, const std::set<std::string>& wanted) {
  std::ifstream in(dictionary);
  if (!in) throw ErrorInFile(dictionary, "cannot open the pronunciation dictionary");
  std::map<std::string, std::vector<std::string>> words;
  for (std::string line; std::getline(in, line);) {
    const size_t end = line.find_first_of(" \t(");
    if (end == 0 || end == std::string::npos) continue;
    const std::string word = line.substr(0, end);
    if (wanted.count(word) != 0) words[word].push_back(line.substr(line.find_first_of(" \t")));
  }
  return words;
}

// ps_set_jsgf_string as pocketsphinx does it (the public rule, the configuration's -lw), freeing
// the parsed grammar: Debian 12's pocketsphinx (5prealpha) leaks it (LeakSanitizer in make
// test-asan; fixed upstream in cmusphinx/pocketsphinx#66).
int SetJsgfString(ps_decoder_t* ps, const char* name, const std::string& grammar, float lw) {
  jsgf_t* jsgf = jsgf_parse_string(grammar.c_str(), nullptr);
  if (jsgf == nullptr) return -1;
  int result = -1;
  if (jsgf_rule_t* rule = jsgf_get_public_rule(jsgf)) {
    if (fsg_model_t* fsg = jsgf_build_fsg(jsgf, rule, ps_get_logmath(ps), lw)) {
      result = ps_set_fsg(ps, name, fsg);  // the search keeps its own reference
      fsg_model_free(fsg);
    }
  }
  jsgf_grammar_free(jsgf);
  return result;
}

// cmudict is American, and one accent's. A marker's words also get the other readings of their
// vowels that English speakers use, so that one speaker's "baxter" or "dog" is not a worse fit
// than another marker's word: a final ER also as AH (non-rhotic "baxter", B AE K S T AH), AA
// and AO for each other (the LOT vowel, and the cot-caught merger: cmudict's "dog" is D AO G,
// many say D AA G), AE also as AA (the open TRAP vowel of southern British speech). On the
// development set these keep more utterances right than AA as AO alone (bench/results.voice.txt).
std::vector<std::string> WithAccentVariants(const std::vector<std::string>& prons) {
  std::vector<std::string> out;
  auto add = [&](const std::string& v) {
    if (std::find(out.begin(), out.end(), v) == out.end()) out.push_back(v);
  };
  // Every combination of the substitutions, the dictionary's own reading first.
  for (const std::string& p : prons) {
    const std::vector<std::string> phones = Tokens(p);
    std::vector<std::vector<std::string>> choices;
    for (size_t i = 0; i < phones.size(); ++i) {
      const std::string& ph = phones[i];
      if (ph == "AA") {
        choices.push_back({"AA", "AO"});
      } else if (ph == "AO") {
        choices.push_back({"AO", "AA"});
      } else if (ph == "AE") {
        choices.push_back({"AE", "AA"});
      } else if (ph == "ER" && i + 1 == phones.size()) {
        choices.push_back({"ER", "AH"});
      } else {
        choices.push_back({ph});
      }
    }
    std::vector<size_t> pick(choices.size(), 0);
    while (true) {
      std::string v;
      for (size_t i = 0; i < choices.size(); ++i) v += " " + choices[i][pick[i]];
      add(v);
      size_t i = 0;
      while (i < pick.size() && ++pick[i] == choices[i].size()) pick[i++] = 0;
      if (i == pick.size()) break;
    }
  }
  return out;
}

// The readings of a term: every combination of its words' readings (accent variants included).
std::vector<std::vector<std::string>> TermReadings(
    const std::vector<std::string>& words,
    const std::map<std::string, std::vector<std::string>>& known) {
  std::vector<std::vector<std::string>> readings{{}};
  for (const std::string& w : words) {
    std::vector<std::vector<std::string>> next;
    for (const std::string& p : WithAccentVariants(known.at(w))) {
      const std::vector<std::string> phones = Tokens(p);
      for (const auto& r : readings) {
        next.push_back(r);
        next.back().insert(next.back().end(), phones.begin(), phones.end());
      }
    }
    readings = std::move(next);
  }
  return readings;
}

// Levenshtein distance between two phone strings.
size_t PhoneDistance(const std::vector<std::string>& a, const std::vector<std::string>& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

struct Pass {
  bool decoded = false;
  std::string text;       // without the d_ prefixes
  std::string term;       // the destination words
  double score = 0.0;     // path score
  double acoustic = 0.0;  // its acoustic part (the sum over the words and silences)
  int frames = 0;
  int destination_frames = 0;
  int destination_start = 0, destination_end = -1;  // first and last frame of the destination
  int checked_end = -1;                // last frame of the destination and the words after it
  double destination_acoustic = 0.0;   // acoustic score of the destination words
  std::vector<VoiceSegment> segments;  // every word (phone) of the path
};

// Acoustic score of the segments of `p` centred within [start, end].
double AcousticWithin(const Pass& p, int start, int end) {
  double sum = 0.0;
  for (const VoiceSegment& s : p.segments) {
    const int middle = (s.start + s.end) / 2;
    if (middle >= start && middle <= end) sum += s.acoustic;
  }
  return sum;
}

std::string Quoted(const std::string& s) { return "'" + s + "'"; }

// The decoder's search of grammar i (appended, not "g" + ...: GCC 12's -Wrestrict false positive).
std::string SearchName(size_t i) {
  std::string name = "g";
  return name.append(std::to_string(i));
}

std::string Number(double v, int digits = 2) {
  char text[32];
  std::snprintf(text, sizeof text, "%.*f", digits, v);
  return text;
}

}  // namespace

struct Recognizer::Decoder {
  fs::path dictionary;  // the small dictionary file (the first decoder's), removed with it
  ps_decoder_t* ps = nullptr;
  double frequency_warp = 1.0;
  ~Decoder() {
    if (ps != nullptr) ps_free(ps);
    std::error_code ec;
    if (!dictionary.empty()) fs::remove(dictionary, ec);
  }

  Pass Decode(const std::string& search, const std::vector<int16_t>& samples) {
    // ps_start_stream resets the front end's noise estimate (-remove_noise), which ps_start_utt
    // keeps: without it each decode would start from the noise the previous one ended with, and
    // the markers' scores would depend on the order of the decodes and on earlier utterances.
    if (ps_set_search(ps, search.c_str()) < 0 || ps_start_stream(ps) < 0 || ps_start_utt(ps) < 0 ||
        ps_process_raw(ps, samples.data(), samples.size(), FALSE, TRUE) < 0 || ps_end_utt(ps) < 0) {
      throw Error("pocketsphinx failed to decode with the " + search + " search");
    }
    Pass pass;
    int32 score = 0;
    const char* hyp = ps_get_hyp(ps, &score);
    pass.frames = ps_get_n_frames(ps);
    if (hyp == nullptr || *hyp == '\0') return pass;
    pass.decoded = true;
    pass.score = score;
    std::vector<std::string> words, term;
    std::istringstream in(hyp);
    for (std::string w; in >> w;) {
      const bool destination = w.rfind("d_", 0) == 0;
      if (destination) w = w.substr(2);
      if (w.rfind("phone_", 0) == 0) w = w.substr(6);
      std::replace(w.begin(), w.end(), '_', '\'');
      words.push_back(w);
      if (destination) term.push_back(w);
    }
    pass.text = Join(words);
    pass.term = Join(term);
    for (ps_seg_t* seg = ps_seg_iter(ps); seg != nullptr; seg = ps_seg_next(seg)) {
      int32 ascr = 0, lscr = 0, lback = 0;
      ps_seg_prob(seg, &ascr, &lscr, &lback);
      pass.acoustic += ascr;
      int sf = 0, ef = 0;
      ps_seg_frames(seg, &sf, &ef);
      const std::string w = ps_seg_word(seg);
      pass.segments.push_back({w, sf, ef, static_cast<double>(ascr)});
      // Words after the destination ("please", "thank you") are checked with it: a tail can
      // otherwise swallow the rest of a place that is not on the map ("the dog thank you" for
      // "the cafeteria").
      if (pass.destination_frames > 0 && w[0] != '<' && w[0] != '[') pass.checked_end = ef;
      if (w.rfind("d_", 0) != 0) continue;
      if (pass.destination_frames == 0) pass.destination_start = sf;
      pass.destination_end = ef;
      pass.checked_end = ef;
      pass.destination_frames += ef - sf + 1;
      pass.destination_acoustic += ascr;
    }
    return pass;
  }
};

namespace {

double OwnGap(const Recognition& r) {
  return r.nbest.empty() ? kNotMeasured : r.nbest[0].gap_per_frame;
}

double OwnMargin(const Recognition& r) {
  if (r.nbest.size() < 2 || !r.nbest[1].decoded) return kNotMeasured;
  return (r.nbest[0].score - r.nbest[1].score) / std::max(1, r.destination_frames);
}

bool Understood(const Recognition& r) {
  return !r.nbest.empty() && r.nbest[0].decoded && r.garbage_decoded;
}

}  // namespace

double Recognition::gap() const {
  double g = OwnGap(*this);
  for (const Recognition& o : other_warps) g = std::max(g, OwnGap(o));
  return g;
}

double Recognition::margin() const {
  if (!warps_agree()) return -kNotMeasured;
  double m = OwnMargin(*this);
  for (const Recognition& o : other_warps) m = std::min(m, OwnMargin(o));
  return m;
}

bool Recognition::warps_agree() const {
  for (const Recognition& o : other_warps) {
    if (nbest.empty() || o.nbest.empty() || o.nbest[0].place != nbest[0].place) return false;
  }
  return true;
}

Verdict Judge(const Recognition& r, const VoiceOptions& options) {
  if (r.rms < options.min_speech_rms) return Verdict::kNoSpeech;
  if (!Understood(r) || !std::all_of(r.other_warps.begin(), r.other_warps.end(), Understood)) {
    return Verdict::kNotUnderstood;
  }
  if (r.gap() > options.max_gap_per_frame) return Verdict::kNotOnMap;
  if (!r.warps_agree() || r.margin() < options.min_margin_per_frame ||
      r.nbest[0].sounds_like >= 0) {
    return Verdict::kAmbiguous;
  }
  return Verdict::kAccepted;
}

const char* VerdictName(Verdict v) {
  switch (v) {
    case Verdict::kAccepted:
      return "accepted";
    case Verdict::kNoSpeech:
      return "no speech";
    case Verdict::kNotUnderstood:
      return "not understood";
    case Verdict::kNotOnMap:
      return "not on the map";
    case Verdict::kAmbiguous:
      return "ambiguous";
  }
  return "?";
}

Recognizer::Recognizer(const std::vector<NamedPlace>& places, const VoiceOptions& options,
                       Grammar grammar)
    : options_(options) {
  const fs::path hmm = options.model_dir / "en-us";
  const fs::path dict = options.model_dir / "cmudict-en-us.dict";
  for (const fs::path& p : {hmm, dict}) {
    if (!fs::exists(p)) {
      throw Error("speech model file " + p.string() +
                  " is missing: install pocketsphinx-en-us (tools/install-deps.sh)");
    }
  }
  const bool command = grammar == Grammar::kCommand;
  const std::string rules = command ? kCommandRules : kAnswerRules;
  const std::vector<std::string> lead_words =
      GrammarWords((std::string(command ? kCommandRule : kAnswerRule) + rules).c_str());
  auto spelled = [](std::string token) {
    std::replace(token.begin(), token.end(), '_', '\'');
    return token;
  };
  // Every term of every place: the name and aliases without a leading article (the grammar has
  // its own optional "the"), and a two-word term also in the other order ("dog robot").
  struct Term {
    std::vector<std::string> words;
    bool written;  // a name or alias as the markers write it (else a reversed order)
  };
  std::vector<std::vector<Term>> terms(places.size());
  std::set<std::string> wanted;
  for (const std::string& w : lead_words) wanted.insert(spelled(w));
  for (size_t i = 0; i < places.size(); ++i) {
    std::vector<std::string> written{places[i].name};
    written.insert(written.end(), places[i].aliases.begin(), places[i].aliases.end());
    for (const std::string& t : written) {
      std::vector<std::string> words = SpokenWords(t);
      if (command && words.size() > 1 &&
          (words[0] == "the" || words[0] == "a" || words[0] == "an")) {
        words.erase(words.begin());
      }
      if (words.empty()) continue;
      terms[i].push_back({words, true});
      if (command && words.size() == 2) terms[i].push_back({{words[1], words[0]}, false});
      wanted.insert(words.begin(), words.end());
    }
  }
  const auto known = ReadPronunciations(dict, wanted);
  for (const std::string& w : lead_words) {
    if (known.count(spelled(w)) == 0) {
      throw Error("the command word '" + spelled(w) + "' is not in " + dict.string());
    }
  }
  // Unspeakable terms are left out. A term two places write is left out of both; a reversed
  // order is kept only when no other place writes or reverses to it.
  std::map<std::string, std::set<size_t>> writers, reversers;
  for (size_t i = 0; i < places.size(); ++i) {
    for (const Term& t : terms[i]) (t.written ? writers : reversers)[Join(t.words)].insert(i);
  }
  std::vector<std::set<std::string>> chosen(places.size());
  for (size_t i = 0; i < places.size(); ++i) {
    for (const Term& t : terms[i]) {
      const std::string joined = Join(t.words);
      if (!std::all_of(t.words.begin(), t.words.end(),
                       [&](auto& w) { return known.count(w) != 0; })) {
        if (t.written)
          skipped_.push_back(joined + " (" + places[i].name + ": a word not in cmudict)");
        continue;
      }
      const bool keep = t.written ? writers[joined].size() == 1
                                  : writers[joined].empty() && reversers[joined].size() == 1;
      if (keep) {
        chosen[i].insert(joined);
      } else if (t.written) {
        skipped_.push_back(joined + " (" + places[i].name + ": another marker has this name too)");
      }
    }
  }
  // A term one phone away from another place's term ("fish" and "dish", "fox" and "box") is
  // not told apart reliably: when it is heard, the tool asks for the full name instead.
  // Each term's readings, once.
  std::vector<std::map<std::string, std::vector<std::vector<std::string>>>> readings_of(
      places.size());
  for (size_t i = 0; i < places.size(); ++i) {
    for (const std::string& t : chosen[i]) readings_of[i][t] = TermReadings(SpokenWords(t), known);
  }
  sounds_like_.assign(places.size(), {});
  for (size_t i = 0; i < places.size(); ++i) {
    for (const auto& [t, readings] : readings_of[i]) {
      for (size_t j = 0; j < places.size() && sounds_like_[i].count(t) == 0; ++j) {
        if (j == i) continue;
        for (const auto& [u, others] : readings_of[j]) {
          const bool near = std::any_of(readings.begin(), readings.end(), [&](const auto& a) {
            return std::any_of(others.begin(), others.end(),
                               [&](const auto& b) { return PhoneDistance(a, b) <= 1; });
          });
          if (near) {
            sounds_like_[i][t] = j;
            break;
          }
        }
      }
    }
  }
  std::set<std::string> used(lead_words.begin(), lead_words.end());
  std::string dictionary_text;
  auto add_word = [&](const std::string& token, const std::string& word, bool accents = false) {
    std::vector<std::string> prons = known.at(word);
    if (accents) prons = WithAccentVariants(prons);
    for (size_t p = 0; p < prons.size(); ++p) {
      dictionary_text += token;
      if (p > 0) dictionary_text.append("(").append(std::to_string(p + 1)).append(")");
      dictionary_text.append(prons[p]).append("\n");
    }
  };
  for (const std::string& w : used) add_word(w, spelled(w));
  std::set<std::string> destination_words;
  const std::string header = "#JSGF V1.0;\ngrammar strata_route;\n";
  for (size_t i = 0; i < places.size(); ++i) {
    speakable_.push_back(!chosen[i].empty());
    std::string alternatives;
    for (const std::string& t : chosen[i]) {
      std::string token = Join(SpokenWords(t), "d_");
      std::replace(token.begin(), token.end(), '\'', '_');
      alternatives += (alternatives.empty() ? "" : " | ") + token;
      for (const std::string& w : SpokenWords(t)) destination_words.insert(w);
    }
    grammars_.push_back(header + (command ? kCommandRule : kAnswerRule) + rules +
                        "<dest> = " + (alternatives.empty() ? "<VOID>" : alternatives) + ";\n");
  }
  for (const std::string& w : destination_words) {
    std::string token = "d_" + w;
    std::replace(token.begin(), token.end(), '\'', '_');
    add_word(token, w, true);
  }
  std::string phones = "<phone> = ";
  for (size_t i = 0; i < kPhones.size(); ++i) {
    phones += (i ? " | phone_" : "phone_") + kPhones[i];
    dictionary_text += "phone_" + kPhones[i] + " " + kPhones[i] + "\n";
  }
  grammars_.push_back(header + "public <command> = <phone>+;\n" + phones + ";\n");
  if (std::none_of(speakable_.begin(), speakable_.end(), [](bool b) { return b; })) {
    throw Error("no marker name can be spoken: none has all its words in " + dict.string() +
                " (and is not shared by two markers)");
  }

  static std::atomic<int> counter{0};
  dictionary_ = dictionary_text;
  // -dither no: the samples get a deterministic dither of our own in Recognize (sphinxbase's
  // dither draws from one process-wide generator, so its noise would depend on what was decoded
  // before and race between threads). The model's feat.params sets batch CMN: the whole
  // utterance's mean, nothing carried over from the previous utterance.
  std::vector<double> warps{options.frequency_warp};
  if (options.second_frequency_warp > 0.0) warps.push_back(options.second_frequency_warp);
  for (double frequency_warp : warps) {
    auto decoder = std::make_unique<Decoder>();
    decoder->frequency_warp = frequency_warp;
    if (decoders_.empty()) {
      decoder->dictionary =
          fs::temp_directory_path() / ("strata-route-" + std::to_string(::getpid()) + "-" +
                                       std::to_string(counter++) + ".dict");
      WriteFileAtomic(decoder->dictionary, dictionary_);
    }
    const fs::path& dictionary_file =
        decoders_.empty() ? decoder->dictionary : decoders_.front()->dictionary;
    const std::string warp = Number(frequency_warp, 4);
    cmd_ln_t* config = cmd_ln_init(
        nullptr, ps_args(), TRUE, "-hmm", hmm.c_str(), "-dict", dictionary_file.c_str(), "-dither",
        "no", "-beam", "1e-80", "-wbeam", "1e-60", "-pbeam", "1e-80", "-warp_type",
        "inverse_linear", "-warp_params", warp.c_str(), "-logfn", "/dev/null", nullptr);
    if (config == nullptr) throw Error("pocketsphinx: cannot create the configuration");
    decoder->ps = ps_init(config);
    cmd_ln_free_r(config);
    if (decoder->ps == nullptr) {
      throw Error("pocketsphinx: cannot load the model in " + options.model_dir.string());
    }
    for (size_t i = 0; i < grammars_.size(); ++i) {
      if (i < places.size() && !speakable_[i]) continue;
      const bool garbage = i == places.size();
      const float lw =
          static_cast<float>(garbage ? options.garbage_language_weight
                                     : cmd_ln_float_r(ps_get_config(decoder->ps), "-lw"));
      if (SetJsgfString(decoder->ps, SearchName(i).c_str(), grammars_[i], lw) < 0) {
        throw Error("pocketsphinx refused the grammar:\n" + grammars_[i]);
      }
    }
    decoders_.push_back(std::move(decoder));
  }
}

Recognizer::~Recognizer() = default;

Recognition Recognizer::Recognize(const Pcm16& audio) {
  double sum_sq = 0.0;
  for (int16_t s : audio.samples) sum_sq += double(s) * s;
  const double rms = audio.samples.empty() ? 0.0 : std::sqrt(sum_sq / audio.samples.size());
  if (rms < options_.min_speech_rms) {
    Recognition r;
    r.rms = rms;
    return r;
  }
  // One least significant bit of dither from a generator restarted for every utterance: exact
  // digital silence (synthesised or trimmed files) has zero energy, whose log derails the features.
  std::vector<int16_t> samples = audio.samples;
  uint32_t state = 12345u;
  for (int16_t& s : samples) {
    state = state * 1664525u + 1013904223u;
    if ((state >> 16) & 1u && s < 32767) ++s;
  }
  Recognition r = Hear(*decoders_.front(), samples);
  r.rms = rms;
  for (size_t k = 1; k < decoders_.size(); ++k) {
    r.other_warps.push_back(Hear(*decoders_[k], samples));
    r.other_warps.back().rms = rms;
  }
  return r;
}

Recognition Recognizer::Hear(Decoder& decoder, const std::vector<int16_t>& samples) const {
  Recognition r;
  r.frequency_warp = decoder.frequency_warp;
  const size_t n = speakable_.size();
  std::vector<Pass> passes(n);
  for (size_t i = 0; i < n; ++i) {
    if (speakable_[i]) passes[i] = decoder.Decode(SearchName(i), samples);
  }
  const Pass garbage = decoder.Decode(SearchName(n), samples);
  r.garbage_decoded = garbage.decoded;
  r.garbage_score = garbage.score;
  r.garbage_acoustic = garbage.acoustic;
  r.garbage_segments = garbage.segments;
  r.frames = garbage.frames;
  std::vector<size_t> order;
  for (size_t i = 0; i < n; ++i) {
    if (speakable_[i]) order.push_back(i);
  }
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    if (passes[a].decoded != passes[b].decoded) return passes[a].decoded;
    return passes[a].score > passes[b].score;
  });
  r.destination_frames = order.empty() ? 0 : passes[order[0]].destination_frames;
  for (size_t i : order) {
    VoiceCandidate c;
    c.place = i;
    c.decoded = passes[i].decoded;
    c.text = passes[i].text;
    c.term = passes[i].term;
    c.score = passes[i].score;
    c.acoustic = passes[i].acoustic;
    c.destination_frames = passes[i].destination_frames;
    c.segments = passes[i].segments;
    if (const auto at = sounds_like_[i].find(c.term); at != sounds_like_[i].end()) {
      c.sounds_like = static_cast<int>(at->second);
    }
    // The phone loop against the destination words over the frames they span: the lead is
    // left out of the comparison (a misheard "navigate to" says nothing about the place).
    const Pass& p = passes[i];
    c.gap_per_frame = c.decoded && p.destination_frames > 0
                          ? (AcousticWithin(garbage, p.destination_start, p.checked_end) -
                             AcousticWithin(p, p.destination_start, p.checked_end)) /
                                std::max(1, p.checked_end - p.destination_start + 1)
                          : kNotMeasured;
    r.nbest.push_back(c);
  }
  return r;
}

const VoiceCandidate& AcceptedCandidate(const Recognition& r, const std::vector<NamedPlace>& places,
                                        const VoiceOptions& options, const fs::path& source) {
  auto guesses = [&](size_t count) {
    std::string list;
    for (size_t k = 0; k < std::min(count, r.nbest.size()); ++k) {
      const VoiceCandidate& c = r.nbest[k];
      if (!c.decoded) break;
      list += (list.empty() ? "" : ", ") + Quoted(places[c.place].name) + " (heard \"" + c.text +
              "\", gap " + Number(c.gap_per_frame) + " per frame)";
    }
    return list.empty() ? std::string("none") : list;
  };
  switch (Judge(r, options)) {
    case Verdict::kAccepted:
      return r.nbest[0];
    case Verdict::kNoSpeech:
      throw ErrorInFile(source, "no speech (RMS amplitude " + Number(r.rms) + " < " +
                                    Number(options.min_speech_rms) +
                                    "): say \"go to the <destination>\"");
    case Verdict::kNotUnderstood:
      throw ErrorInFile(source,
                        "no command recognised (noise, or words no grammar holds): say \"go to "
                        "the <destination>\"");
    case Verdict::kNotOnMap:
      throw ErrorInFile(source, "does not sound like a destination on this map (gap " +
                                    Number(r.gap()) + " per frame > " +
                                    Number(options.max_gap_per_frame) +
                                    "); best guesses: " + guesses(3) + "; nothing was routed");
    case Verdict::kAmbiguous: {
      const VoiceCandidate& best = r.nbest[0];
      const std::string a = places[best.place].name;
      if (!r.warps_agree()) {
        const std::string b = places[r.other_warps.front().nbest[0].place].name;
        throw ErrorInFile(source, Quoted(a) + " or " + Quoted(b) +
                                      "? the two front ends (frequency warps " +
                                      Number(r.frequency_warp) + " and " +
                                      Number(r.other_warps.front().frequency_warp) +
                                      ") heard different places: say the full name, \"" + a +
                                      "\" or \"" + b + "\"; best guesses: " + guesses(2));
      }
      if (best.sounds_like >= 0) {
        const std::string b = places[best.sounds_like].name;
        throw ErrorInFile(source, Quoted(a) + " or " + Quoted(b) + "? \"" + best.term +
                                      "\" is one sound away from a name of " + Quoted(b) +
                                      ": say the full name, \"" + a + "\" or \"" + b +
                                      "\"; best guesses: " + guesses(2));
      }
      const std::string b = places[r.nbest[1].place].name;
      throw ErrorInFile(source, Quoted(a) + " or " + Quoted(b) +
                                    "? they sound alike here (margin " + Number(r.margin()) +
                                    " per frame < " + Number(options.min_margin_per_frame) +
                                    "): say the full name, \"" + a + "\" or \"" + b +
                                    "\"; best guesses: " + guesses(2));
    }
  }
  throw Error("internal: unknown verdict");
}

Json RecognitionJson(const Recognition& r, const std::vector<NamedPlace>& places,
                     const VoiceOptions& options) {
  Json nbest = Json::array();
  for (const VoiceCandidate& c : r.nbest) {
    Json item = {{"marker", places[c.place].name}, {"decoded", c.decoded}};
    if (c.decoded) {
      item["text"] = c.text;
      item["term"] = c.term;
      item["score"] = c.score;
      item["acoustic_score"] = c.acoustic;
      item["gap_per_frame"] = c.gap_per_frame;
      if (c.sounds_like >= 0) item["sounds_like"] = places[c.sounds_like].name;
    }
    nbest.push_back(item);
  }
  Json others = Json::array();
  for (const Recognition& o : r.other_warps) {
    Json item = {{"frequency_warp", o.frequency_warp}};
    if (!o.nbest.empty() && o.nbest[0].decoded) {
      item["marker"] = places[o.nbest[0].place].name;
      item["text"] = o.nbest[0].text;
      item["score"] = o.nbest[0].score;
    }
    item["gap_per_frame"] = std::min(OwnGap(o), kNotMeasured);
    item["margin_per_frame"] = std::min(OwnMargin(o), 1e6);
    others.push_back(item);
  }
  return Json{{"nbest", nbest},
              {"garbage_score", r.garbage_score},
              {"garbage_acoustic_score", r.garbage_acoustic},
              {"frames", r.frames},
              {"destination_frames", r.destination_frames},
              {"gap_per_frame", r.gap()},
              {"margin_per_frame", std::clamp(r.margin(), -1e6, 1e6)},
              {"other_warps", others},
              {"warps_agree", r.warps_agree()},
              {"max_gap_per_frame", options.max_gap_per_frame},
              {"min_margin_per_frame", options.min_margin_per_frame},
              {"frequency_warp", options.frequency_warp},
              {"second_frequency_warp", options.second_frequency_warp},
              {"verdict", VerdictName(Judge(r, options))}};
}

}  // namespace strata::route
