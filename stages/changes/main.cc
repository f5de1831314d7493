// strata-changes GRID... --out DIR: the cells that changed between sessions of one building.
#include "common/cli.h"
#include "stages/changes/changes.h"

int main(int argc, char** argv) {
  strata::cli::Tool tool("strata-changes",
                         "Compares the occupancy grids of several sessions in one map frame "
                         "(earliest first): the regions occupied in one session and free in a "
                         "later one, or the reverse; writes changes.json and changes.pgm.");
  strata::changes::Options o;
  CLI::App& app = tool.app();
  app.add_option("grids", o.grids,
                 "Each session's grid, earliest first: a grid.yaml or a strata-rasterize folder")
      ->required()
      ->expected(2, 1 << 16);
  tool.AddOutOption(&o.out);
  strata::changes::OptionTable().AddFlags(app, &o);
  return tool.Run(argc, argv, [&] { strata::changes::Run(o); });
}
