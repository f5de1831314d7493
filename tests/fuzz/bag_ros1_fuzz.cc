// Fuzz target: the ROS 1 bag reader (formats/bag) on a whole file in memory: open, every message,
// the summary from the index. Seeds: formats/bag/testdata's bags (written by python3-rosbag).
#include "common/file_io.h"
#include "formats/bag/bag.h"
#include "tests/fuzz/fuzz_support.h"

namespace strata::fuzz {

std::vector<Seed> Seeds() {
  const std::filesystem::path dir =
      std::filesystem::path(STRATA_FUZZ_SOURCE_DIR) / "formats/bag/testdata";
  std::vector<Seed> seeds;
  for (const char* name : {"ros1_none.bag", "ros1_bz2.bag", "ros1_lz4.bag"}) {
    seeds.push_back({std::string("seed-") + name, ReadFileText(dir / name)});
  }
  return seeds;
}

}  // namespace strata::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace strata::fuzz;
  Guard([&] {
    auto reader =
        strata::bag::Reader::OpenBytes(std::vector<uint8_t>(data, data + size), "fuzz.bag");
    strata::bag::MessageView m;
    while (reader->Next(&m)) {
    }
    reader->Summarize();
  });
  return 0;
}
