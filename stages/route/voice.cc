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

// cmudict is American. A marker's words also get the British readings of their vowels, so that
// an en-gb speaker's "baxter" (B AE K S T AH, no r) or "fox" (F AO K S) is not a worse fit than
// another marker's word: a final ER also as AH (non-rhotic), AA also as AO (the LOT vowel).
std::vector<std::string> WithBritishVariants(const std::vector<std::string>& prons) {
  std::vector<std::string> out = prons;
  for (const std::string& p : prons) {
    std::string v = " ";
    v.append(p, p.find_first_not_of(" \t")).append(" ");
    for (size_t at; (at = v.find(" AA ")) != std::string::npos;) v.replace(at, 4, " AO ");
    if (v.size() >= 4 && v.compare(v.size() - 4, 4, " ER ") == 0)
      v.replace(v.size() - 4, 4, " AH ");
    v = v.substr(0, v.size() - 1);
    if (std::find(out.begin(), out.end(), v) == out.end()) out.push_back(v);
  }
  return out;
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
  int checked_end = -1;               // last frame of the destination and the words after it
  double destination_acoustic = 0.0;  // acoustic score of the destination words
  struct Segment {
    int start, end;
    double acoustic;
  };
  std::vector<Segment> segments;  // every word (phone) of the path
};

// Acoustic score of the segments of `p` centred within [start, end].
double AcousticWithin(const Pass& p, int start, int end) {
  double sum = 0.0;
  for (const Pass::Segment& s : p.segments) {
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
  fs::path dictionary;  // the small dictionary file, removed with the decoder
  ps_decoder_t* ps = nullptr;
  ~Decoder() {
    if (ps != nullptr) ps_free(ps);
    std::error_code ec;
    if (!dictionary.empty()) fs::remove(dictionary, ec);
  }

  Pass Decode(const std::string& search, const std::vector<int16_t>& samples) {
    if (ps_set_search(ps, search.c_str()) < 0 || ps_start_utt(ps) < 0 ||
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
      pass.segments.push_back({sf, ef, static_cast<double>(ascr)});
      const std::string w = ps_seg_word(seg);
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

double Recognition::margin() const {
  if (nbest.size() < 2 || !nbest[1].decoded) return 1e9;
  return (nbest[0].score - nbest[1].score) / std::max(1, destination_frames);
}

Verdict Judge(const Recognition& r, const VoiceOptions& options) {
  if (r.rms < options.min_speech_rms) return Verdict::kNoSpeech;
  if (r.nbest.empty() || !r.nbest[0].decoded || !r.garbage_decoded) return Verdict::kNotUnderstood;
  if (r.gap() > options.max_gap_per_frame) return Verdict::kNotOnMap;
  if (r.margin() < options.min_margin_per_frame) return Verdict::kAmbiguous;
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
  std::set<std::string> used(lead_words.begin(), lead_words.end());
  std::string dictionary_text;
  auto add_word = [&](const std::string& token, const std::string& word, bool british = false) {
    std::vector<std::string> prons = known.at(word);
    if (british) prons = WithBritishVariants(prons);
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

  decoder_ = std::make_unique<Decoder>();
  static std::atomic<int> counter{0};
  decoder_->dictionary = fs::temp_directory_path() / ("strata-route-" + std::to_string(::getpid()) +
                                                      "-" + std::to_string(counter++) + ".dict");
  dictionary_ = dictionary_text;
  WriteFileAtomic(decoder_->dictionary, dictionary_);
  // -dither no: the samples get a deterministic dither of our own in Recognize (sphinxbase's
  // dither draws from one process-wide generator, so its noise would depend on what was decoded
  // before and race between threads). The model's feat.params sets batch CMN: the whole
  // utterance's mean, nothing carried over from the previous utterance.
  cmd_ln_t* config =
      cmd_ln_init(nullptr, ps_args(), TRUE, "-hmm", hmm.c_str(), "-dict",
                  decoder_->dictionary.c_str(), "-dither", "no", "-beam", "1e-80", "-wbeam",
                  "1e-60", "-pbeam", "1e-80", "-logfn", "/dev/null", nullptr);
  if (config == nullptr) throw Error("pocketsphinx: cannot create the configuration");
  if (options.frequency_warp != 1.0) {
    cmd_ln_set_str_r(config, "-warp_type", "inverse_linear");
    cmd_ln_set_str_r(config, "-warp_params", Number(options.frequency_warp, 4).c_str());
  }
  decoder_->ps = ps_init(config);
  cmd_ln_free_r(config);
  if (decoder_->ps == nullptr) {
    throw Error("pocketsphinx: cannot load the model in " + options.model_dir.string());
  }
  for (size_t i = 0; i < grammars_.size(); ++i) {
    if (i < places.size() && !speakable_[i]) continue;
    const bool garbage = i == places.size();
    const float lw =
        static_cast<float>(garbage ? options.garbage_language_weight
                                   : cmd_ln_float_r(ps_get_config(decoder_->ps), "-lw"));
    if (SetJsgfString(decoder_->ps, SearchName(i).c_str(), grammars_[i], lw) < 0) {
      throw Error("pocketsphinx refused the grammar:\n" + grammars_[i]);
    }
  }
}

Recognizer::~Recognizer() = default;

Recognition Recognizer::Recognize(const Pcm16& audio) {
  Recognition r;
  double sum_sq = 0.0;
  for (int16_t s : audio.samples) sum_sq += double(s) * s;
  r.rms = audio.samples.empty() ? 0.0 : std::sqrt(sum_sq / audio.samples.size());
  if (r.rms < options_.min_speech_rms) return r;
  // One least significant bit of dither from a generator restarted for every utterance: exact
  // digital silence (synthesised or trimmed files) has zero energy, whose log derails the features.
  std::vector<int16_t> samples = audio.samples;
  uint32_t state = 12345u;
  for (int16_t& s : samples) {
    state = state * 1664525u + 1013904223u;
    if ((state >> 16) & 1u && s < 32767) ++s;
  }
  const size_t n = speakable_.size();
  std::vector<Pass> passes(n);
  for (size_t i = 0; i < n; ++i) {
    if (speakable_[i]) passes[i] = decoder_->Decode(SearchName(i), samples);
  }
  const Pass garbage = decoder_->Decode(SearchName(n), samples);
  r.garbage_decoded = garbage.decoded;
  r.garbage_score = garbage.score;
  r.garbage_acoustic = garbage.acoustic;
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
    // The phone loop against the destination words over the frames they span: the lead is
    // left out of the comparison (a misheard "navigate to" says nothing about the place).
    const Pass& p = passes[i];
    c.gap_per_frame = c.decoded && p.destination_frames > 0
                          ? (AcousticWithin(garbage, p.destination_start, p.checked_end) -
                             AcousticWithin(p, p.destination_start, p.checked_end)) /
                                std::max(1, p.checked_end - p.destination_start + 1)
                          : 1e9;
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
      const std::string a = places[r.nbest[0].place].name, b = places[r.nbest[1].place].name;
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
    }
    nbest.push_back(item);
  }
  return Json{{"nbest", nbest},
              {"garbage_score", r.garbage_score},
              {"garbage_acoustic_score", r.garbage_acoustic},
              {"frames", r.frames},
              {"destination_frames", r.destination_frames},
              {"gap_per_frame", r.gap()},
              {"margin_per_frame", std::min(r.margin(), 1e6)},
              {"max_gap_per_frame", options.max_gap_per_frame},
              {"min_margin_per_frame", options.min_margin_per_frame},
              {"frequency_warp", options.frequency_warp},
              {"verdict", VerdictName(Judge(r, options))}};
}

}  // namespace strata::route
