#include "stages/route/confirm.h"

#include <algorithm>
#include <cctype>
#include <istream>
#include <ostream>

#include "common/error.h"

namespace strata::route {

bool AskYesNo(const std::string& question, const std::filesystem::path& answer_voice,
              const VoiceOptions& options, std::istream& in, std::ostream& out) {
  out << question << " [yes/no]" << std::endl;
  if (!answer_voice.empty()) {
    const std::vector<NamedPlace> answers = {{"yes", {"yeah", "yes please", "correct"}},
                                             {"no", {"nope", "no thanks", "wrong", "cancel"}}};
    Recognizer recognizer(answers, options, Recognizer::Grammar::kAnswer);
    const Recognition heard =
        recognizer.Recognize(ReadCommandWav(answer_voice, options.max_seconds));
    const VoiceCandidate& c = AcceptedCandidate(heard, answers, options, answer_voice);
    out << "heard \"" << c.text << "\"" << std::endl;
    return c.place == 0;
  }
  std::string line;
  if (!std::getline(in, line)) throw Error("no answer to \"" + question + "\": nothing routed");
  std::string word;
  for (unsigned char c : line) {
    if (!std::isspace(c)) word.push_back(static_cast<char>(std::tolower(c)));
  }
  if (word == "yes" || word == "y") return true;
  if (word == "no" || word == "n") return false;
  throw Error("answer '" + line + "' to \"" + question +
              "\" is neither yes nor no: nothing routed");
}

}  // namespace strata::route
