#pragma once
// --confirm: the destination understood is read back to the person at the controls, who answers
// yes or no (typed, or spoken into a second WAV) before the wheelchair moves.
#include <filesystem>
#include <iosfwd>
#include <string>

#include "stages/route/voice.h"

namespace strata::route {

// Writes `question` and " [yes/no]" to `out`, then reads the answer: from the WAV `answer_voice`
// when it is not empty (recognised against "yes" / "no" with the same rejection as a
// destination), else one line of `in`. Returns true for yes, false for no; an answer that is
// neither (end of input, another word, a refused recording) is an Error.
bool AskYesNo(const std::string& question, const std::filesystem::path& answer_voice,
              const VoiceOptions& options, std::istream& in, std::ostream& out);

}  // namespace strata::route
