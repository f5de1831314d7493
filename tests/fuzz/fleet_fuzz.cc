// Fuzz target: the fleet file reader (formats/fleet, ParseFleet); every accepted row has a
// building and a name that are folder names and options of the documented kinds.
#include "common/error.h"
#include "formats/fleet/fleet.h"
#include "tests/fuzz/fuzz_support.h"

namespace strata::fuzz {

std::vector<Seed> Seeds() {
  return {{"seed-fleet.tsv",
           "# strata.fleet 1\n# building\tlog\toptions\n"
           "east\tlogs/monday\tPIPELINE=laser\tLASER_MATCH_OPTS=--keyframe-distance 0.3\n"
           "east\t/data/tuesday.log.gz\n"
           "west\tbags/chair7.bag\tNAME=chair7-am\tSLURM_MEM_MB=4000\tSEED=3\n"}};
}

}  // namespace strata::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace strata::fuzz;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  Guard([&] {
    const strata::fleet::Fleet fleet = strata::fleet::ParseFleet(text, "fuzz.tsv");
    for (const strata::fleet::Row& row : fleet.rows) {
      if (row.building.empty() || row.name.empty() || row.building.find('/') != std::string::npos ||
          row.name.find('/') != std::string::npos || row.name == ".." || row.name[0] == '.') {
        throw std::logic_error("an accepted row's building or name is not a folder name");
      }
      (void)strata::fleet::SlurmResource(row, "SLURM_MEM_MB", 1);
    }
  });
  return 0;
}
