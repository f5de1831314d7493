// Fuzz target: the ROS 1 bag reader (formats/bag) on a whole file in memory: open, every message,
// the summary from the index. Seeds: formats/bag/testdata's bags (written by python3-rosbag).
#include "tests/fuzz/bag_fuzz.h"

namespace strata::fuzz {
std::vector<Seed> Seeds() { return BagSeeds({"ros1_none.bag", "ros1_bz2.bag", "ros1_lz4.bag"}); }
}  // namespace strata::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  strata::fuzz::FuzzBagBytes(data, size, "fuzz.bag");
  return 0;
}
