// Fuzz target: the MCAP reader (formats/bag) on a whole file in memory: open, every message, the
// summary from the message indexes. Seeds: formats/bag/testdata's MCAP files (npm @mcap/core).
#include "tests/fuzz/bag_fuzz.h"

namespace strata::fuzz {
std::vector<Seed> Seeds() {
  return BagSeeds({"mcap_none.mcap", "mcap_lz4.mcap", "mcap_zstd.mcap", "mcap_unchunked.mcap",
                   "mcap_ros1.mcap"});
}
}  // namespace strata::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  strata::fuzz::FuzzBagBytes(data, size, "fuzz.mcap");
  return 0;
}
