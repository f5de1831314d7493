// strata-route BUNDLE --to NAME|X,Y [--from NAME|X,Y,YAW] [--voice WAV [--confirm]] --out DIR
#include "common/cli.h"
#include "stages/route/route.h"

int main(int argc, char** argv) {
  strata::cli::Tool tool(
      "strata-route",
      "Plans a path on a map bundle to a destination named by text, by voice or "
      "by coordinates (costmap from grid and cloud, Dijkstra or A*, smoothing).");
  strata::route::Options o;
  CLI::App& app = tool.app();
  app.add_option("bundle", o.bundle,
                 "Map bundle folder (grid.yaml, markers.json, trajectory.tum, "
                 "cloud.pcd)")
      ->required();
  app.add_option("--to", o.to, "Destination: a marker name or alias, or X,Y in metres");
  app.add_option("--from", o.from,
                 "Start: a marker name, or X,Y,YAW (m, rad); default: the trajectory's last pose");
  app.add_option("--voice", o.voice,
                 "Spoken destination, 16 kHz mono 16-bit PCM WAV (\"take me to the <name>\", the "
                 "name alone, ...); refused below the confidence thresholds")
      ->check(CLI::ExistingFile);
  app.add_flag("--confirm", o.confirm,
               "Print the destination understood and wait for yes/no on stdin (or --confirm-voice) "
               "before planning is written out");
  app.add_option("--confirm-voice", o.confirm_voice,
                 "With --confirm: the spoken answer (yes/no) as a second WAV instead of stdin")
      ->check(CLI::ExistingFile);
  app.add_option("--voice-max-gap", o.speech.max_gap_per_frame,
                 "Refuse an utterance whose best marker explains the destination words this much "
                 "worse than free phones (log units per frame; default chosen on the development "
                 "set)");
  app.add_option("--voice-min-margin", o.speech.min_margin_per_frame,
                 "Refuse (as ambiguous) when the best marker beats the second by less than this "
                 "(log units per frame; default chosen on the development set)");
  app.add_option("--voice-max-seconds", o.speech.max_seconds,
                 "Longest recording accepted, s (longer ones are refused from the WAV header)")
      ->check(CLI::PositiveNumber);
  tool.AddOutOption(&o.out);
  app.add_flag("--astar", o.planner.astar, "Plan with A* instead of Dijkstra (same optimal cost)");
  app.add_flag("--gltf", o.gltf, "Also write map.glb with the path layer");
  app.add_flag("!--no-cloud", o.use_cloud, "Ignore the cloud's obstacle points");
  app.add_option("--unknown", o.unknown, "Unknown space: lethal, free or cost")
      ->check(CLI::IsMember({"lethal", "free", "cost"}));
  // An int for CLI11: a uint8_t option is parsed and its default printed as a character.
  int unknown_cost = o.costmap.unknown_cost;
  app.add_option("--unknown-cost", unknown_cost,
                 "Cost of unknown cells with --unknown "
                 "cost (1..252)")
      ->check(CLI::Range(1, 252));
  app.add_option("--footprint-radius", o.costmap.footprint_radius_m,
                 "Wheelchair footprint radius, m")
      ->check(CLI::Range(0.0, 5.0));
  app.add_option("--footprint-padding", o.costmap.footprint_padding_m,
                 "Added to the radius, m (negative: one cell diagonal, exact for the disc)");
  app.add_option("--inflation-radius", o.costmap.inflation_radius_m,
                 "Distance from obstacles where the cost reaches 0, m")
      ->check(CLI::Range(0.0, 20.0));
  app.add_option("--cost-scaling", o.costmap.cost_scaling_factor,
                 "Exponential decay of the inflation cost, 1/m")
      ->check(CLI::PositiveNumber);
  app.add_option("--cost-weight", o.planner.cost_weight,
                 "Weight of the inflation cost in the step cost (0: shortest)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--obstacle-min-z", o.costmap.obstacle_min_z_m,
                 "Cloud obstacle points below this height are ignored, m");
  app.add_option("--obstacle-max-z", o.costmap.obstacle_max_z_m,
                 "Cloud obstacle points above this height are ignored, m");
  app.add_option("--goal-max-distance", o.goal.max_distance_m,
                 "Farthest a goal cell may be from its marker (path distance), m")
      ->check(CLI::PositiveNumber);
  app.add_option("--goal-margin", o.goal_margin_m,
                 "The goal keeps this much more than the footprint from mapped obstacles when it "
                 "can, m (map error: supports the sensors miss)")
      ->check(CLI::Range(0.0, 2.0));
  app.add_option("--path-margin", o.path_margin_m,
                 "Segments of the shortened path keep this much more than the footprint from "
                 "mapped obstacles where the planned path did, m")
      ->check(CLI::Range(0.0, 2.0));
  app.add_option("--speech-model", o.speech.model_dir,
                 "PocketSphinx model folder (en-us/ and cmudict-en-us.dict)");
  return tool.Run(argc, argv, [&] {
    o.costmap.unknown_cost = static_cast<uint8_t>(unknown_cost);
    strata::Progress progress = strata::Progress::Silent();
    strata::route::Run(o, progress);
  });
}
