// Fuzz target: the keyframes.txt reader (formats/keyframes, Parse); an accepted file is written
// back and must read back to the same keyframes.
#include "common/error.h"
#include "formats/keyframes/keyframes.h"
#include "tests/fuzz/fuzz_support.h"

namespace strata::fuzz {

std::vector<Seed> Seeds() {
  return {{"seed-keyframes.txt",
           keyframes::Format({{0, 0, 976052857.337}, {7, 12, 976052859.1}, {40, 95, 0.25}})}};
}

}  // namespace strata::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace strata::fuzz;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  Guard([&] {
    const auto k = strata::keyframes::Parse(text, "fuzz.txt");
    const auto back = strata::keyframes::Parse(strata::keyframes::Format(k), "fuzz-back.txt");
    if (back.size() != k.size()) throw std::logic_error("keyframes round trip changed the count");
    for (size_t i = 0; i < k.size(); ++i) {
      if (back[i].node_id != k[i].node_id || back[i].scan_index != k[i].scan_index ||
          back[i].stamp != k[i].stamp) {
        throw std::logic_error("keyframes round trip changed a keyframe");
      }
    }
  });
  return 0;
}
