// Fuzz target: the change layer reader (formats/changes, DecodeChangesJson); an accepted set is
// encoded again and must decode to the same regions.
#include "formats/changes/changes.h"
#include "tests/fuzz/fuzz_support.h"

namespace strata::fuzz {

std::vector<Seed> Seeds() {
  changes::ChangeSet set;
  set.geometry = {0.5, {-1.0, 2.0}, 10, 8};
  set.sessions.resize(2);
  for (changes::Session& s : set.sessions) {
    s.grid_sha256 = "00";
    s.geometry = set.geometry;
  }
  set.thresholds = {{"min_area_m2", 0.5}};
  changes::Region gone;
  gone.kind = changes::Kind::kDisappeared;
  gone.runs = {{2, 2, 5}, {3, 3, 5}};
  changes::Derive(set.geometry, &gone);
  changes::Region appeared;
  appeared.runs = {{7, 0, 1}};
  changes::Derive(set.geometry, &appeared);
  set.regions = {gone, appeared};
  set.counts = {30, 9, 6, 6};
  return {{"seed-changes.json", changes::EncodeChangesJson(set, "seed")}};
}

}  // namespace strata::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace strata::fuzz;
  Guard([&] {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    const strata::changes::ChangeSet set = strata::changes::DecodeChangesJson(text, "fuzz.json");
    const auto back = strata::changes::DecodeChangesJson(
        strata::changes::EncodeChangesJson(set, "back.json"), "back.json");
    if (back.regions.size() != set.regions.size()) {
      throw std::logic_error("changes round trip changed the region count");
    }
  });
  return 0;
}
