// strata-align --session LOG GRAPH [--session LOG GRAPH]... --out DIR: the sessions in one map
// frame (global branch-and-bound search of submaps, verified by agreement), as a joint graph.
#include <string>
#include <utility>
#include <vector>

#include "common/cli.h"
#include "stages/align/align.h"

int main(int argc, char** argv) {
  strata::cli::Tool tool(
      "strata-align",
      "Finds where each later session lies in the map of the earlier ones (no initial guess) and "
      "writes the joint pose graph with inter-session loop edges and align.json.");
  strata::align::Options o;
  std::vector<std::pair<std::string, std::string>> sessions;
  CLI::App& app = tool.app();
  app.add_option("--session", sessions,
                 "LOG GRAPH: a session's strata log folder and its optimised graph folder "
                 "(work/optimize); repeated, the first one's frame is the map frame")
      ->required();
  tool.AddOutOption(&o.out);
  strata::align::OptionTable().AddFlags(app, &o);
  tool.AddThreadsOption(&o.threads);
  return tool.Run(argc, argv, [&] {
    for (const auto& [log, graph] : sessions) o.sessions.push_back({log, graph});
    strata::align::Run(o, tool.name());
  });
}
