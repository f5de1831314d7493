// Fuzz target: the MCAP reader (formats/bag) on a whole file in memory: open, every message,
// the summary from the message indexes. Seeds: formats/bag/testdata's MCAP files (written by npm
// @mcap/core).
#include "common/file_io.h"
#include "formats/bag/bag.h"
#include "tests/fuzz/fuzz_support.h"

namespace strata::fuzz {

std::vector<Seed> Seeds() {
  const std::filesystem::path dir =
      std::filesystem::path(STRATA_FUZZ_SOURCE_DIR) / "formats/bag/testdata";
  std::vector<Seed> seeds;
  for (const char* name : {"mcap_none.mcap", "mcap_lz4.mcap", "mcap_zstd.mcap",
                           "mcap_unchunked.mcap", "mcap_ros1.mcap"}) {
    seeds.push_back({std::string("seed-") + name, ReadFileText(dir / name)});
  }
  return seeds;
}

}  // namespace strata::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace strata::fuzz;
  Guard([&] {
    auto reader =
        strata::bag::Reader::OpenBytes(std::vector<uint8_t>(data, data + size), "fuzz.mcap");
    strata::bag::MessageView m;
    while (reader->Next(&m)) {
    }
    reader->Summarize();
  });
  return 0;
}
