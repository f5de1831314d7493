// Fuzz target: the moves file of strata-sim (stages/sim, LoadMoves on a file) against the ward of
// examples/ward.json. Seed: examples/moves/ward_rearranged.json.
#include "common/file_io.h"
#include "stages/sim/world.h"
#include "tests/fuzz/fuzz_support.h"

namespace strata::fuzz {
namespace {
const std::filesystem::path kSource(STRATA_FUZZ_SOURCE_DIR);
}

std::vector<Seed> Seeds() {
  return {{"seed-ward-rearranged.json",
           ReadFileText(kSource / "examples/moves/ward_rearranged.json")}};
}

}  // namespace strata::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace strata::fuzz;
  static const strata::sim::World ward = strata::sim::LoadWorld(kSource / "examples/ward.json");
  const std::filesystem::path path = ScratchFolder() / "moves.json";
  WriteBytes(path, std::string_view(reinterpret_cast<const char*>(data), size));
  Guard([&] {
    strata::sim::World world = ward;
    strata::sim::LoadMoves(path, &world);
  });
  return 0;
}
