#include "common/cli.h"
#include "stages/bundle/bundle.h"

int main(int argc, char** argv) {
  strata::cli::Tool tool("strata-bundle",
                         "Gathers the pipeline's stage outputs into one map bundle folder.");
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
  return tool.Run(argc, argv, [&] { strata::bundle::Run(options); });
}
