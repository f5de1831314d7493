// Fuzz target: strata-bundle's reading of align.json (stages/bundle/sessions.h, `strata-bundle
// aligned` and the manifest's sessions): the input is align.json, listed with its SHA-256 in a
// joint graph folder's manifest; AlignedSessions checks its format, version and sessions.
#include "common/file_io.h"
#include "common/manifest.h"
#include "stages/bundle/sessions.h"
#include "tests/fuzz/fuzz_support.h"

namespace strata::fuzz {

std::vector<Seed> Seeds() {
  const Json audit = {{"format", "strata.align"},
                      {"version", 1},
                      {"sessions",
                       {{{"index", 0},
                         {"log_sha256", "00"},
                         {"graph_sha256", "11"},
                         {"aligned", true},
                         {"reason", "the map frame"}},
                        {{"index", 1},
                         {"log_sha256", "22"},
                         {"graph_sha256", "33"},
                         {"aligned", false},
                         {"reason", "not aligned: no agreement"}}}},
                      {"candidates", Json::array()}};
  return {{"seed-align.json", audit.dump(2) + "\n"}};
}

}  // namespace strata::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace strata::fuzz;
  namespace fs = std::filesystem;
  const fs::path joint = ScratchFolder() / "joint";
  ResetFolder(joint);
  WriteBytes(joint / "align.json", std::string_view(reinterpret_cast<const char*>(data), size));
  strata::Manifest manifest;
  manifest.format = "strata.posegraph";
  manifest.tool = "strata-fuzz";
  manifest.tool_version = "0.1.0";
  manifest.AddFile(joint, "align", "align.json");
  strata::WriteManifest(joint, manifest);
  Guard([&] { strata::bundle::AlignedSessions(joint); });
  return 0;
}
