#pragma once
// The one command-line convention of every strata tool:
//   strata-<stage> INPUT... --out DIR [--long-flags]
// `--help` and `--version` work everywhere; exit 0 done, 1 failed (bad data, unusable result),
// 2 usage or configuration error. Options are registered once, with their help text, through
// CLI11, so the usage text cannot drift from the options.
//
// A main() is only:
//   int main(int argc, char** argv) {
//     strata::cli::Tool tool("strata-optimize", "Optimises a pose graph.");
//     strata::optimize::Options options;
//     tool.app().add_option("graph", options.graph, "…")->required();
//     tool.AddOutOption(&options.out);
//     return tool.Run(argc, argv, [&] { strata::optimize::Run(options, tool.progress()); });
//   }
#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

namespace strata::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailed = 1;
inline constexpr int kExitUsage = 2;

class Tool {
 public:
  Tool(std::string name, std::string description);
  CLI::App& app() { return app_; }
  const std::string& name() const { return name_; }

  // Registers the required `--out DIR` option. The tool's wall time and peak memory are
  // written to DIR/resources.json (outside the manifest, which stays deterministic) just before
  // DIR/manifest.json, so the manifest stays the last file written and a failed resources write
  // leaves no manifest (after the run for a tool that writes no manifest in DIR). Before the run,
  // temporaries that atomic writes of a killed earlier run left under DIR are removed
  // (RemoveStaleTemporaries).
  // `required` false: a tool whose subcommands need no --out checks it itself.
  void AddOutOption(std::filesystem::path* out, bool required = true);
  // For a tool that writes DIR/resources.json itself (strata-bundle gathers every stage's into
  // one summary): the tool's own figures are then not written over that file.
  void KeepOwnResourcesFile() { keep_own_resources_ = true; }
  // Registers `--threads N` (default: the environment's STRATA_THREADS, else all cores), so one
  // variable sets every stage of a pipeline. Outputs never depend on it.
  void AddThreadsOption(int* threads);

  // Parses argv and runs `body`, mapping exceptions to messages and exit codes.
  int Run(int argc, char** argv, const std::function<void()>& body);

 private:
  std::string name_;
  CLI::App app_;
  std::filesystem::path* out_ = nullptr;
  bool keep_own_resources_ = false;
};

// Number of worker threads for `--threads 0` (all cores).
// The environment variable every stage's --threads defaults to when set.
inline constexpr const char* kThreadsVariable = "STRATA_THREADS";

int DefaultThreads();

// Positional paths read as pairs (a session's two inputs, e.g. LOG TRAJECTORY, repeated for
// several sessions): throws UsageError naming `pair` unless there are one or more whole pairs.
std::vector<std::pair<std::filesystem::path, std::filesystem::path>> PathPairs(
    const std::vector<std::filesystem::path>& paths, const std::string& pair);

// Adds a stage's own timing (e.g. strata-optimize's certificate seconds) to the resources.json
// its Tool writes next, beside the wall time: like it, outside the byte-identical outputs.
void RecordResourceFigure(const std::string& key, double value);

}  // namespace strata::cli
