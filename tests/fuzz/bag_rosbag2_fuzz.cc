// Fuzz target: the rosbag2 reader (formats/bag). Selector 0: one .db3 database in memory (SQLite's
// deserialisation); 1: a metadata.yaml in a folder beside the split files of
// formats/bag/testdata/rosbag2_split (written by Python's sqlite3). Open, every message, the
// summary.
#include "tests/fuzz/bag_fuzz.h"

namespace strata::fuzz {
std::vector<Seed> Seeds() {
  std::vector<Seed> seeds = BagSeeds(
      {"rosbag2_old_schema.db3", "rosbag2_split/split_0.db3", "rosbag2_zstd_message/bag_0.db3"}, 0);
  for (Seed& s : BagSeeds({"rosbag2_split/metadata.yaml"}, 1)) seeds.push_back(std::move(s));
  return seeds;
}
}  // namespace strata::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace strata::fuzz;
  const Selected in = Select(data, size, 2);
  if (in.selector == 0) {
    FuzzBagBytes(reinterpret_cast<const uint8_t*>(in.rest.data()), in.rest.size(), "fuzz.db3");
    return 0;
  }
  static const std::filesystem::path dir = [] {
    const std::filesystem::path d = ScratchFolder() / "rosbag2";
    ResetFolder(d);
    for (const char* name : {"split_0.db3", "split_1.db3"}) {
      WriteBytes(d / name, strata::ReadFileText(BagTestData() / "rosbag2_split" / name));
    }
    return d;
  }();
  WriteBytes(dir / "metadata.yaml", in.rest);
  Guard([&] { ReadWholeBag(*strata::bag::Reader::Open(dir)); });
  return 0;
}
