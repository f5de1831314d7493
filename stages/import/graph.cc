// g2o and TORO 2D pose graphs -> Strata pose graph folder (formats/posegraph).
#include <system_error>

#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "common/version.h"
#include "formats/posegraph/posegraph.h"
#include "stages/import/import.h"

namespace strata::import {
namespace fs = std::filesystem;

void ImportGraph(const Options& options, const std::string& tool) {
  const bool g2o = options.source == "g2o";
  // Read and check the whole graph before touching the output folder.
  const posegraph::Graph graph =
      g2o ? posegraph::ReadG2oFile(options.input) : posegraph::ReadToroFile(options.input);
  EnsureWritableDirectory(options.out);
  std::error_code ec;
  fs::remove(options.out / "manifest.json", ec);  // never a stale manifest over a new graph
  Manifest manifest;
  manifest.tool = tool;
  manifest.tool_version = kVersion;
  manifest.AddInput(options.out, options.input, options.source);
  manifest.options = {{"source", options.source}};
  manifest.extra["report"] = {{"initialisation",
                               "VERTEX lines when present, else chained edge measurements "
                               "(formats/posegraph InitializeBySpanningTree)"}};
  posegraph::WriteGraphFolder(options.out, graph, manifest);
}

}  // namespace strata::import
