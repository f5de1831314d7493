#include <cstring>
#include <iostream>
#include <vector>

#include "common/cli.h"
#include "common/error.h"
#include "stages/bundle/bundle.h"

namespace {

// strata-bundle aligned ALIGN_DIR: the aligned sessions' indices on one line (sessions.mk).
int Aligned(int argc, char** argv) {
  strata::cli::Tool tool("strata-bundle aligned",
                         "Prints the indices of the sessions a joint graph's align.json says "
                         "are aligned, space-separated.");
  std::filesystem::path align;
  tool.app().add_option("align", align, "Joint graph folder written by strata-align")->required();
  return tool.Run(argc, argv, [&] {
    std::string line;
    for (const int64_t k : strata::bundle::AlignedSessions(align)) {
      line += (line.empty() ? "" : " ") + std::to_string(k);
    }
    std::cout << line << "\n";
  });
}

// strata-bundle reuse BASE --out OUT: BASE's sessions checked and linked into OUT; prints each
// session's log folder, one a line (sessions.mk, make map BASE=).
int Reuse(int argc, char** argv) {
  strata::cli::Tool tool("strata-bundle reuse",
                         "Checks every stage folder of an earlier bundle's sessions against its "
                         "manifest (SHA-256 of files and inputs), links them into OUT and prints "
                         "each session's log folder, one a line.");
  std::filesystem::path base, out;
  tool.app().add_option("base", base, "The earlier bundle (make map's OUT)")->required();
  tool.AddOutOption(&out);
  return tool.Run(argc, argv, [&] {
    for (const auto& log : strata::bundle::ReuseSessions(base, out)) {
      std::cout << log.generic_string() << "\n";
    }
  });
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && (std::strcmp(argv[1], "aligned") == 0 || std::strcmp(argv[1], "reuse") == 0)) {
    const bool aligned = std::strcmp(argv[1], "aligned") == 0;
    std::vector<char*> args(argv, argv + argc);
    args.erase(args.begin() + 1);
    return aligned ? Aligned(argc - 1, args.data()) : Reuse(argc - 1, args.data());
  }
  strata::cli::Tool tool("strata-bundle",
                         "Gathers the pipeline's stage outputs into one map bundle folder. "
                         "`strata-bundle aligned --help`, `strata-bundle reuse --help`: the "
                         "helpers of make map's several sessions.");
  strata::bundle::Options options;
  tool.app()
      .add_option(
          "stages", options.stages,
          "Stage output folders in pipeline order (a later one's layer replaces an earlier one's)")
      ->required();
  tool.AddOutOption(&options.out);
  tool.KeepOwnResourcesFile();  // resources.json is the summary of every stage's
  tool.app().add_option("--max-scene-points", options.max_scene_points,
                        "Points kept in map.glb (the PCD keeps all)");
  tool.app().add_option("--name", options.name, "Name of the map shown in the report");
  tool.app().add_option("--left-out", options.left_out,
                        "strata-fleet's left-out rows (strata.fleet-left-out JSON): the logs of "
                        "the building that were not mapped, listed in the manifest");
  std::vector<std::filesystem::path> sessions;
  tool.app()
      .add_option("--session", sessions,
                  "LOG WORK: a session's log and work folder (repeat for every session, in "
                  "order; needs --align)")
      ->expected(2)
      ->take_all();
  tool.app().add_option("--align", options.align,
                        "Joint graph folder with align.json: the manifest lists the sessions");
  return tool.Run(argc, argv, [&] {
    for (size_t i = 0; i + 1 < sessions.size(); i += 2) {
      options.sessions.push_back({sessions[i], sessions[i + 1]});
    }
    strata::bundle::Run(options);
  });
}
