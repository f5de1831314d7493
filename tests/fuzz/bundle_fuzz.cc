// Fuzz target: strata-bundle's reading of a stage folder (stages/bundle): the input is the
// stage's manifest.json, beside a valid trajectory.tum and markers.json; bundle::Run checks it
// (format, version, every listed file inside the folder with its SHA-256) and builds the bundle.
#include "common/file_io.h"
#include "common/manifest.h"
#include "formats/markers/markers.h"
#include "formats/trajectory/tum.h"
#include "stages/bundle/bundle.h"
#include "tests/fuzz/fuzz_support.h"

namespace strata::fuzz {
namespace fs = std::filesystem;
namespace {

const fs::path& BaseStage() {
  static const fs::path dir = [] {
    const fs::path d = ScratchFolder() / "base-stage";
    ResetFolder(d);
    trajectory::Trajectory t;
    for (int i = 0; i < 3; ++i) {
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.translation() = Eigen::Vector3d(0.5 * i, 0.0, 0.0);
      t.push_back({1.0 + i, pose});
    }
    trajectory::WriteTum(d / "trajectory.tum", t);
    markers::MarkerSet set;
    markers::Marker m;
    m.name = "door";
    m.position = {1.0, 0.5, 0.0};
    set.markers.push_back(m);
    markers::WriteMarkers(d / "markers.json", set);
    Manifest manifest;
    manifest.format = "strata.fuzz_stage";
    manifest.tool = "strata-fuzz";
    manifest.tool_version = "0.1.0";
    manifest.AddFile(d, "trajectory", "trajectory.tum");
    manifest.AddFile(d, "markers", "markers.json");
    WriteManifest(d, manifest);
    return d;
  }();
  return dir;
}

}  // namespace

std::vector<Seed> Seeds() {
  return {{"seed-manifest.json", ReadFileText(BaseStage() / "manifest.json")}};
}

}  // namespace strata::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace strata::fuzz;
  namespace fs = std::filesystem;
  const fs::path stage = ScratchFolder() / "stage";
  ResetFolder(stage);
  for (const char* name : {"trajectory.tum", "markers.json"}) {
    fs::copy_file(BaseStage() / name, stage / name);
  }
  WriteBytes(stage / "manifest.json", std::string_view(reinterpret_cast<const char*>(data), size));
  Guard([&] {
    strata::bundle::Options options;
    options.stages = {stage};
    options.out = ScratchFolder() / "bundle";
    ResetFolder(options.out);
    strata::bundle::Run(options);
  });
  return 0;
}
