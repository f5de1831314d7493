// Fuzz target: the rosbag2 reader (formats/bag). Selector 0: one .db3 database in memory (SQLite's
// deserialisation); 1: a metadata.yaml in a folder beside the split files of
// formats/bag/testdata/rosbag2_split (written by Python's sqlite3). Open, every message, the
// summary.
#include "common/file_io.h"
#include "formats/bag/bag.h"
#include "tests/fuzz/fuzz_support.h"

namespace strata::fuzz {
namespace {

const std::filesystem::path& TestData() {
  static const std::filesystem::path dir =
      std::filesystem::path(STRATA_FUZZ_SOURCE_DIR) / "formats/bag/testdata";
  return dir;
}

void ReadAll(strata::bag::Reader& reader) {
  strata::bag::MessageView m;
  while (reader.Next(&m)) {
  }
  reader.Summarize();
}

}  // namespace

std::vector<Seed> Seeds() {
  return {
      {"seed-old_schema.db3", WithSelector(0, ReadFileText(TestData() / "rosbag2_old_schema.db3"))},
      {"seed-split_0.db3", WithSelector(0, ReadFileText(TestData() / "rosbag2_split/split_0.db3"))},
      {"seed-zstd_message.db3",
       WithSelector(0, ReadFileText(TestData() / "rosbag2_zstd_message/bag_0.db3"))},
      {"seed-metadata.yaml",
       WithSelector(1, ReadFileText(TestData() / "rosbag2_split/metadata.yaml"))}};
}

}  // namespace strata::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace strata::fuzz;
  const Selected in = Select(data, size, 2);
  if (in.selector == 0) {
    Guard([&] {
      auto reader = strata::bag::Reader::OpenBytes(
          std::vector<uint8_t>(in.rest.begin(), in.rest.end()), "fuzz.db3");
      ReadAll(*reader);
    });
    return 0;
  }
  static const std::filesystem::path dir = [] {
    const std::filesystem::path d = ScratchFolder() / "rosbag2";
    ResetFolder(d);
    for (const char* name : {"split_0.db3", "split_1.db3"}) {
      WriteBytes(d / name, strata::ReadFileText(TestData() / "rosbag2_split" / name));
    }
    return d;
  }();
  WriteBytes(dir / "metadata.yaml", in.rest);
  Guard([&] { ReadAll(*strata::bag::Reader::Open(dir)); });
  return 0;
}
