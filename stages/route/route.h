#pragma once
// strata-route: "where am I, where shall I go, how do I get there" on a map bundle.
//
//   strata-route BUNDLE --to NAME|X,Y [--from NAME|X,Y,YAW] [--voice WAV] --out DIR
//
// Reads BUNDLE/grid.yaml (+ grid.pgm), BUNDLE/markers.json, BUNDLE/trajectory.tum and, when
// present, BUNDLE/cloud.pcd (its obstacle points become lethal cells in the height band). Builds
// the costmap (core/planning/costmap.h), picks the start (a pose, a marker, or by default the last
// pose of the trajectory) and the goal (a marker named by text or voice, or coordinates; the goal
// cell is the nearest reachable free cell beside it), plans with Dijkstra (or A*) and smooths the
// path. Writes into DIR:
//   path.json      format "strata.path" v1: poses, length, cost, the matched marker, the start
//                  (the path: Dijkstra's cost-optimal cells, then the taut string through their
//                  corridor, planning::ShortenPath, keeping path_margin_m where it can)
//   route.png      the grid with the costmap, the path, start, goal and markers drawn
//   costmap.pgm/.yaml  the costmap planned on, nav2 raw mode (formats/grid WriteCostmap)
//   map.glb        with --gltf: the map scene (grid, cloud, markers, trajectory) with the path
//   manifest.json  format "strata.route" v1, written last
// An unknown or ambiguous destination, an unreachable goal, silence or an unknown spoken word is
// an Error (exit 1) and nothing is written.
#include <filesystem>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/manifest.h"
#include "common/options.h"
#include "common/progress.h"
#include "core/planning/costmap.h"
#include "core/planning/planner.h"
#include "stages/route/destination.h"
#include "stages/route/voice.h"
#include "types/pose2.h"

namespace strata::route {

inline constexpr const char* kPathFormat = "strata.path";
inline constexpr int kPathVersion = 1;
inline constexpr const char* kManifestFormat = "strata.route";
inline constexpr int kManifestVersion = 1;

struct Options {
  std::filesystem::path bundle;  // the map bundle folder
  std::string to;                // destination: marker name or alias, or "X,Y" in metres
  std::string from;              // start: marker name, "X,Y,YAW"; empty: last trajectory pose
  std::filesystem::path voice;   // spoken destination (16 kHz mono 16-bit WAV) instead of --to
  // Ask before planning: print the destination understood and read "yes" or "no" from
  // confirm_input (stdin in the tool) or, when confirm_voice is set, hear it from that WAV.
  bool confirm = false;
  std::filesystem::path confirm_voice;
  std::istream* confirm_input = nullptr;   // default std::cin
  std::ostream* confirm_output = nullptr;  // default std::cout
  std::filesystem::path out;               // folder to write; its manifest is written last
  bool use_cloud = true;                   // add the cloud's obstacle points to the costmap
  bool gltf = false;                       // also write map.glb with the path layer
  std::string unknown = "lethal";          // unknown space: "lethal", "free" or "cost"
  planning::CostmapOptions costmap;        // footprint, inflation, height band
  planning::PlannerOptions planner;        // Dijkstra/A*, cost weight
  planning::GoalSearchOptions goal;        // how far from a marker its goal cell may be
  // Margins beyond the footprint (inscribed radius) for map error. The goal cell keeps
  // goal_margin_m more from every mapped obstacle when such a cell is within reach (else the
  // nearest footprint-safe one is taken, and path.json says so): an object's support can be
  // invisible to both sensors (the ward's kitchen table top: above the laser plane, and seen by
  // the camera only beyond its grazing-angle dropout), so its mapped edge is short of the true one.
  double goal_margin_m = 0.15;
  // Segments the shortening adds (ShortenPath) keep path_margin_m more than the footprint from
  // mapped obstacles (or what their own ends keep, if less), so the taut path does not run at
  // exactly the inscribed radius. Ward bundle: 0.05 m cost up to 2 % more length for 0.005 m
  // more of the least clearance on the true grid; 0.02 m half that length.
  double path_margin_m = 0.02;
  VoiceOptions speech;  // recogniser model and rejection thresholds
};

// What a route run found (also what path.json holds).
struct RouteResult {
  Pose2 start;                     // the requested start pose
  std::string start_source;        // "trajectory", "pose" or "marker"
  Eigen::Vector2d start_cell_m;    // centre of the start cell (snapped if the pose was not free)
  double start_snap_m = 0.0;       // path distance from the start pose to that cell
  Eigen::Vector2d target_m;        // the destination point (marker or coordinates)
  std::string destination_source;  // "text", "voice" or "coordinates"
  std::optional<DestinationMatch> match;   // for a named destination
  std::string marker_name;                 // the matched marker's name
  std::string recognised_text;             // for --voice
  std::optional<Recognition> recognition;  // for --voice: the n-best list and its measures
  Eigen::Vector2d goal_cell_m;             // centre of the goal cell
  double goal_distance_m = 0.0;            // path distance from the target to the goal cell
  bool goal_margin_kept = false;           // the goal cell keeps goal_margin_m (see Options)
  planning::GridPath grid_path;            // the optimal 8-connected path
  std::vector<Pose2> poses;                // the shortened path with headings
  double length_m = 0.0;                   // length of the shortened path
  double cost = 0.0;                       // cost of the shortened path (planner metric)
  planning::CostmapStats costmap_stats;
};

// The parsed inputs of a bundle, kept for repeated queries (tests, benchmark).
struct Map {
  planning::GridFrame frame;
  std::vector<int8_t> occupancy;                 // formats/grid convention
  std::vector<Eigen::Vector3f> obstacle_points;  // cloud points labelled obstacle
  std::vector<std::string> marker_names;
  std::vector<Eigen::Vector3d> marker_positions;
  std::vector<NamedPlace> places;             // names and aliases, same order
  std::vector<Pose2> trajectory;              // map_from_base, in time order
  std::vector<std::filesystem::path> inputs;  // files read, for the manifest
};

Map LoadMap(const std::filesystem::path& bundle, bool use_cloud);
// The costmap of the map under `options` (unknown space policy parsed from options.unknown).
planning::Costmap MakeCostmap(const Map& map, const Options& options,
                              planning::CostmapStats* stats = nullptr);
// What options.voice says, decoded against the map's markers (not yet judged: see
// AcceptedCandidate). Throws Error for a WAV of another format.
Recognition Listen(const Map& map, const Options& options);
// Plans on a loaded map and costmap to options.to, or to what options.voice says (`heard`, when
// given, is its Listen result; a refused utterance is an Error naming the best guesses).
RouteResult PlanRoute(const Map& map, const planning::Costmap& costmap, const Options& options,
                      const Recognition* heard = nullptr);

// Parses "X,Y" / "X,Y,YAW" (metres, radians); nullopt if `text` is not of that form.
std::optional<Eigen::Vector2d> ParseXY(const std::string& text);
std::optional<Pose2> ParseXYYaw(const std::string& text);

// path.json's content.
Json PathJson(const RouteResult& result, const Map& map, const Options& options);

// The whole stage.
// Every option but the bundle, the output folder and the confirmation streams: its flag, help
// and manifest key (the manifest's "options" in this order).
const cli::OptionTable<Options>& OptionTable();

void Run(const Options& options, Progress& progress);

}  // namespace strata::route
