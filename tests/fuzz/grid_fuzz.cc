// Fuzz target: the grid readers (formats/grid). Selector: 0 PGM bytes (DecodePgm), 1 map YAML
// beside a valid grid.pgm (DecodeMapYaml, then ReadMap and ReadCostmap), 2 an EXR float layer
// file (ReadLayerExr), 3 the PGM of a valid map YAML (ReadMap through the files).
#include "common/file_io.h"
#include "formats/grid/grid.h"
#include "tests/fuzz/fuzz_support.h"

namespace strata::fuzz {
namespace fs = std::filesystem;
namespace {

grid::OccupancyGrid SampleGrid() {
  grid::OccupancyGrid g;
  g.resolution_m = 0.05;
  g.origin_m = {-1.0, 2.5};
  g.width = 4;
  g.height = 3;
  g.cells = {0, 0, 100, -1, 0, 50, 100, -1, 0, 0, 0, 100};
  return g;
}

// A valid map folder: grid.pgm + grid.yaml and layer.exr.
const fs::path& BaseFolder() {
  static const fs::path dir = [] {
    const fs::path d = ScratchFolder() / "base-grid";
    ResetFolder(d);
    grid::WriteMap(SampleGrid(), d, "grid");
    grid::FloatLayer layer;
    layer.geometry = SampleGrid().geometry();
    layer.values = {0.f, 0.1f, 0.2f, 0.3f, 0.4f, 0.5f, 0.6f, 0.7f, 0.8f, 0.9f, 1.f, 0.5f};
    grid::WriteLayerExr(layer, d / "layer.exr");
    return d;
  }();
  return dir;
}

}  // namespace

std::vector<Seed> Seeds() {
  const fs::path& d = BaseFolder();
  const std::string pgm = ReadFileText(d / "grid.pgm");
  return {{"seed-grid.pgm", WithSelector(0, pgm)},
          {"seed-grid.yaml", WithSelector(1, ReadFileText(d / "grid.yaml"))},
          {"seed-layer.exr", WithSelector(2, ReadFileText(d / "layer.exr"))},
          {"seed-map.pgm", WithSelector(3, pgm)}};
}

}  // namespace strata::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace strata::fuzz;
  using namespace strata::grid;
  namespace fs = std::filesystem;
  const Selected in = Select(data, size, 4);
  const fs::path dir = ScratchFolder() / "grid";
  Guard([&] {
    switch (in.selector) {
      case 0:
        DecodePgm(in.rest, "fuzz.pgm");
        break;
      case 1: {
        DecodeMapYaml(in.rest, "fuzz.yaml");
        ResetFolder(dir);
        fs::copy_file(BaseFolder() / "grid.pgm", dir / "grid.pgm");
        WriteBytes(dir / "grid.yaml", in.rest);
        ReadMap(dir / "grid.yaml");
        break;
      }
      case 2:
        ResetFolder(dir);
        WriteBytes(dir / "layer.exr", in.rest);
        ReadLayerExr(dir / "layer.exr");
        break;
      default:
        ResetFolder(dir);
        fs::copy_file(BaseFolder() / "grid.yaml", dir / "grid.yaml");
        WriteBytes(dir / "grid.pgm", in.rest);
        ReadMap(dir / "grid.yaml");
    }
  });
  return 0;
}
