// Fuzz target: the stage manifest every stage reads first (common/manifest.h: ParseJson,
// ManifestFromJson, ResolveInside for each listed file).
#include "common/file_io.h"
#include "common/manifest.h"
#include "tests/fuzz/fuzz_support.h"

namespace strata::fuzz {

std::vector<Seed> Seeds() {
  Manifest m;
  m.format = "strata.posegraph";
  m.version = 1;
  m.tool = "strata-fuzz";
  m.tool_version = "0.1.0";
  m.inputs.push_back({"log", "../log/manifest.json", std::string(64, 'a')});
  m.options = {{"threads", 1}};
  m.units = {{"length", "m"}};
  m.files.push_back({"graph", "graph.pgr", std::string(64, 'b')});
  m.files.push_back({"cloud", "clouds/000001.ncl", std::string(64, 'c')});
  return {{"seed-manifest.json", ManifestToJson(m).dump(2) + "\n"}};
}

}  // namespace strata::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace strata::fuzz;
  const std::string text(reinterpret_cast<const char*>(data), size);
  Guard([&] {
    const strata::Manifest m = strata::ManifestFromJson(strata::ParseJson(text, "manifest.json"),
                                                        "manifest.json", "strata.posegraph", {1});
    for (const auto& f : m.files) strata::ResolveInside("/stage", f.path, "manifest.json");
    strata::ManifestToJson(m).dump(2);
  });
  return 0;
}
