#include <iostream>
#include <vector>

#include "common/cli.h"
#include "common/error.h"
#include "stages/bundle/bundle.h"

// `strata-bundle STAGE... --out DIR` gathers a bundle; the subcommands `aligned` and `reuse` are
// the helpers of make map's several sessions (pipelines/sessions.mk).
int main(int argc, char** argv) {
  strata::cli::Tool tool("strata-bundle",
                         "Gathers the pipeline's stage outputs into one map bundle folder. "
                         "`strata-bundle aligned --help`, `strata-bundle reuse --help`: the "
                         "helpers of make map's several sessions.");
  CLI::App& app = tool.app();
  app.require_subcommand(0, 1);
  strata::bundle::Options options;
  std::filesystem::path out;
  tool.AddOutOption(&out, /*required=*/false);
  tool.KeepOwnResourcesFile();  // resources.json is the summary of every stage's

  CLI::App* aligned = app.add_subcommand(
      "aligned",
      "Prints the indices of the sessions a joint graph's align.json says are aligned, "
      "space-separated.");
  std::filesystem::path align_dir;
  aligned->add_option("align", align_dir, "Joint graph folder written by strata-align")->required();
  CLI::App* reuse = app.add_subcommand(
      "reuse",
      "Checks every stage folder of an earlier bundle's sessions against its manifest (SHA-256 "
      "of files and inputs), links them into OUT and prints each session's log folder, one a "
      "line.");
  reuse->fallthrough();
  std::filesystem::path base;
  reuse->add_option("base", base, "The earlier bundle (make map's OUT)")->required();

  // Not marked required: CLI11 would then demand them of the subcommands too; checked below.
  app.add_option("stages", options.stages,
                 "Stage output folders in pipeline order (a later one's layer replaces an "
                 "earlier one's)");
  strata::bundle::OptionTable().AddFlags(app, &options);
  std::vector<std::filesystem::path> sessions;
  app.add_option("--session", sessions,
                 "LOG WORK: a session's log and work folder (repeat for every session, in "
                 "order; needs --align)")
      ->expected(2)
      ->take_all();
  return tool.Run(argc, argv, [&] {
    if (aligned->parsed()) {
      std::string line;
      for (const int64_t k : strata::bundle::AlignedSessions(align_dir)) {
        line += (line.empty() ? "" : " ") + std::to_string(k);
      }
      std::cout << line << "\n";
      return;
    }
    if (reuse->parsed()) {
      if (out.empty()) throw strata::UsageError("strata-bundle reuse BASE needs --out OUT");
      for (const auto& log : strata::bundle::ReuseSessions(base, out)) {
        std::cout << log.generic_string() << "\n";
      }
      return;
    }
    if (options.stages.empty() || out.empty()) {
      throw strata::UsageError(
          "strata-bundle STAGE... --out DIR needs the stage folders and --out (or `strata-bundle "
          "aligned ALIGN_DIR`, `strata-bundle reuse BASE --out OUT`)");
    }
    options.out = out;
    for (size_t i = 0; i + 1 < sessions.size(); i += 2) {
      options.sessions.push_back({sessions[i], sessions[i + 1]});
    }
    strata::bundle::Run(options);
  });
}
