// Fuzz target: the world description of strata-sim (stages/sim, ParseJson + ParseWorld). Seed:
// the ward of examples/ward.json.
#include "common/file_io.h"
#include "common/manifest.h"
#include "stages/sim/world.h"
#include "tests/fuzz/fuzz_support.h"

namespace strata::fuzz {

std::vector<Seed> Seeds() {
  return {{"seed-ward.json",
           ReadFileText(std::filesystem::path(STRATA_FUZZ_SOURCE_DIR) / "examples/ward.json")}};
}

}  // namespace strata::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace strata::fuzz;
  const std::string text(reinterpret_cast<const char*>(data), size);
  Guard([&] { strata::sim::ParseWorld(strata::ParseJson(text, "fuzz.json"), "fuzz.json"); });
  return 0;
}
