#pragma once
// What the bag fuzz targets share: their seeds are formats/bag/testdata's fixtures (written by
// independent tools; we have no bag writer), and each input is read whole.
#include <filesystem>
#include <string>
#include <vector>

#include "common/file_io.h"
#include "formats/bag/bag.h"
#include "tests/fuzz/fuzz_support.h"

namespace strata::fuzz {

inline std::filesystem::path BagTestData() {
  return std::filesystem::path(STRATA_FUZZ_SOURCE_DIR) / "formats/bag/testdata";
}

// Seeds "seed-NAME" from testdata files, each prefixed by `selector` when it is >= 0.
inline std::vector<Seed> BagSeeds(const std::vector<std::string>& names, int selector = -1) {
  std::vector<Seed> seeds;
  for (const std::string& name : names) {
    const std::string bytes = ReadFileText(BagTestData() / name);
    seeds.push_back({"seed-" + std::filesystem::path(name).filename().string(),
                     selector < 0 ? bytes : WithSelector(static_cast<uint8_t>(selector), bytes)});
  }
  return seeds;
}

// Every message, then the summary.
inline void ReadWholeBag(bag::Reader& reader) {
  bag::MessageView m;
  while (reader.Next(&m)) {
  }
  reader.Summarize();
}

// The input as a whole file in memory named `name`, read whole under Guard.
inline void FuzzBagBytes(const uint8_t* data, size_t size, const char* name) {
  Guard([&] {
    ReadWholeBag(*bag::Reader::OpenBytes(std::vector<uint8_t>(data, data + size), name));
  });
}

}  // namespace strata::fuzz
