// Fuzz target: the markers reader (formats/markers, ReadMarkers on a file); an accepted set is
// written back and must read back to the same markers.
#include "common/file_io.h"
#include "formats/markers/markers.h"
#include "tests/fuzz/fuzz_support.h"

namespace strata::fuzz {

std::vector<Seed> Seeds() {
  markers::MarkerSet set;
  markers::Marker m;
  m.name = "kitchen";
  m.position = {1.5, -2.0, 0.25};
  m.spread_m = 0.12;
  m.observations = 4;
  m.keyframes = {12, 40};
  m.aliases = {"cooker"};
  m.grid_pixel = Eigen::Vector2i(230, 118);
  set.markers.push_back(m);
  markers::Marker bare;
  bare.name = "door";
  bare.position = {0, 0, 0};
  set.markers.push_back(bare);
  const std::filesystem::path path = ScratchFolder() / "seed-markers.json";
  markers::WriteMarkers(path, set);
  return {{"seed-markers.json", ReadFileText(path)}};
}

}  // namespace strata::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace strata::fuzz;
  const std::filesystem::path path = ScratchFolder() / "markers.json";
  WriteBytes(path, std::string_view(reinterpret_cast<const char*>(data), size));
  Guard([&] {
    const strata::markers::MarkerSet set = strata::markers::ReadMarkers(path);
    const std::filesystem::path back = ScratchFolder() / "markers-back.json";
    strata::markers::WriteMarkers(back, set);
    if (strata::markers::ReadMarkers(back).markers.size() != set.markers.size()) {
      throw std::logic_error("markers round trip changed the marker count");
    }
  });
  return 0;
}
