#include "stages/route/route.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <iostream>
#include <sstream>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "common/file_io.h"
#include "common/version.h"
#include "formats/grid/grid.h"
#include "formats/markers/markers.h"
#include "formats/trajectory/tum.h"
#include "stages/route/cloud_points.h"
#include "stages/route/confirm.h"
#include "stages/route/route_scene.h"

namespace strata::route {
namespace fs = std::filesystem;
using planning::Cell;

namespace {

std::string Fixed(double v, int digits = 3) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << v;
  return s.str();
}

std::string PointText(const Eigen::Vector2d& p) {
  return "(" + Fixed(p.x()) + ", " + Fixed(p.y()) + ")";
}

std::vector<double> Numbers(const std::string& text) {
  std::vector<double> out;
  std::string item;
  std::istringstream in(text);
  while (std::getline(in, item, ',')) {
    try {
      size_t used = 0;
      const double v = std::stod(item, &used);
      if (item.find_first_not_of(" \t", used) != std::string::npos || !std::isfinite(v)) return {};
      out.push_back(v);
    } catch (const std::exception&) {
      return {};
    }
  }
  return out;
}

planning::UnknownSpace ParseUnknown(const std::string& text) {
  if (text == "lethal") return planning::UnknownSpace::kLethal;
  if (text == "free") return planning::UnknownSpace::kFree;
  if (text == "cost") return planning::UnknownSpace::kUnknownCost;
  throw UsageError("--unknown " + text + ": expected lethal, free or cost");
}

double YawOf(const Eigen::Isometry3d& pose) {
  const Eigen::Matrix3d r = pose.rotation();
  return std::atan2(r(1, 0), r(0, 0));
}

// The traversable cell for a start point: its own cell when free, else the nearest one.
std::pair<Cell, double> StartCell(const planning::Costmap& costmap, const Eigen::Vector2d& p,
                                  const Options& options) {
  const Cell c = costmap.frame.CellAt(p);
  if (!costmap.frame.Contains(c)) {
    throw Error("the start " + PointText(p) + " is outside the grid");
  }
  if (costmap.at(c) <= options.planner.max_cost) return {c, 0.0};
  const std::vector<uint8_t> everywhere(costmap.frame.size(), 1);
  const auto snapped =
      planning::FindGoalCell(costmap, p, everywhere, options.planner.max_cost, options.goal);
  if (!snapped) {
    throw Error("the start " + PointText(p) + " has no free cell within " +
                Fixed(options.goal.max_distance_m, 2) + " m for the " +
                Fixed(options.costmap.footprint_radius_m, 2) + " m footprint");
  }
  return {snapped->cell, snapped->distance_m};
}

void WritePreview(const fs::path& path, const Map& map, const planning::Costmap& costmap,
                  const RouteResult& r) {
  const planning::GridFrame& f = map.frame;
  cv::Mat image(f.height, f.width, CV_8UC3);
  for (int y = 0; y < f.height; ++y) {
    for (int x = 0; x < f.width; ++x) {
      const size_t i = f.Index({x, y});
      const int8_t occ = map.occupancy[i];
      const uint8_t cost = costmap.costs[i];
      cv::Vec3b bgr;
      if (occ < 0) {
        bgr = {205, 205, 205};
      } else if (occ >= 65) {
        bgr = {0, 0, 0};
      } else if (cost == planning::kCostLethal) {
        bgr = {0, 120, 255};  // cloud obstacle the laser missed: orange
      } else if (cost == planning::kCostInscribed) {
        bgr = {170, 170, 255};  // the footprint would touch: pink
      } else {
        const uint8_t v = static_cast<uint8_t>(254 - cost / 4);
        bgr = {v, v, 254};
      }
      image.at<cv::Vec3b>(f.height - 1 - y, x) = bgr;
    }
  }
  auto pixel = [&](const Eigen::Vector2d& p) {
    const Eigen::Vector2d q = (p - f.origin_m) / f.resolution_m;
    return cv::Point(static_cast<int>(std::floor(q.x())),
                     f.height - 1 - static_cast<int>(std::floor(q.y())));
  };
  for (size_t i = 0; i < map.marker_positions.size(); ++i) {
    const cv::Point p = pixel(map.marker_positions[i].head<2>());
    cv::drawMarker(image, p, {200, 0, 255}, cv::MARKER_DIAMOND, 9, 1);
    cv::putText(image, map.marker_names[i], p + cv::Point(6, -4), cv::FONT_HERSHEY_SIMPLEX, 0.35,
                {200, 0, 255}, 1);
  }
  for (size_t i = 1; i < r.poses.size(); ++i) {
    cv::line(image, pixel(r.poses[i - 1].translation()), pixel(r.poses[i].translation()),
             {255, 120, 0}, 2);
  }
  cv::circle(image, pixel(r.start_cell_m), 4, {0, 170, 0}, -1);
  cv::circle(image, pixel(r.goal_cell_m), 4, {0, 0, 220}, -1);
  std::vector<uchar> png;
  if (!cv::imencode(".png", image, png)) throw ErrorInFile(path, "PNG encoding failed");
  WriteFileAtomic(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

}  // namespace

std::optional<Eigen::Vector2d> ParseXY(const std::string& text) {
  const std::vector<double> v = Numbers(text);
  if (v.size() != 2) return std::nullopt;
  return Eigen::Vector2d(v[0], v[1]);
}

std::optional<Pose2> ParseXYYaw(const std::string& text) {
  const std::vector<double> v = Numbers(text);
  if (v.size() != 3) return std::nullopt;
  return Pose2{v[0], v[1], NormalizeAngle(v[2])};
}

Map LoadMap(const fs::path& bundle, bool use_cloud) {
  if (!fs::is_directory(bundle)) throw Error(bundle.string() + ": not a bundle folder");
  Map map;
  const fs::path grid_yaml = bundle / "grid.yaml";
  if (!fs::exists(grid_yaml)) throw ErrorInFile(grid_yaml, "missing: the bundle has no grid");
  const grid::OccupancyGrid grid = grid::ReadMap(grid_yaml);
  map.frame = {grid.resolution_m, grid.origin_m, grid.width, grid.height};
  map.occupancy = grid.cells;
  map.inputs.push_back(grid_yaml);
  map.inputs.push_back(bundle / "grid.pgm");
  const fs::path markers_path = bundle / "markers.json";
  if (fs::exists(markers_path)) {
    const markers::MarkerSet set = markers::ReadMarkers(markers_path);
    if (set.frame != "map") {
      throw ErrorInFile(markers_path, "markers in frame '" + set.frame + "', expected 'map'");
    }
    for (const markers::Marker& m : set.markers) {
      map.marker_names.push_back(m.name);
      map.marker_positions.push_back(m.position);
      map.places.push_back({m.name, m.aliases});
    }
    map.inputs.push_back(markers_path);
  }
  const fs::path trajectory_path = bundle / "trajectory.tum";
  if (fs::exists(trajectory_path)) {
    for (const auto& p : trajectory::ReadTum(trajectory_path)) {
      map.trajectory.push_back({p.pose.translation().x(), p.pose.translation().y(), YawOf(p.pose)});
    }
    map.inputs.push_back(trajectory_path);
  }
  const fs::path cloud_path = bundle / "cloud.pcd";
  if (use_cloud && fs::exists(cloud_path)) {
    map.obstacle_points = ReadObstaclePoints(cloud_path);
    map.inputs.push_back(cloud_path);
  }
  return map;
}

planning::Costmap MakeCostmap(const Map& map, const Options& options,
                              planning::CostmapStats* stats) {
  planning::CostmapOptions o = options.costmap;
  o.unknown = ParseUnknown(options.unknown);
  return planning::BuildCostmap(map.frame, map.occupancy, map.obstacle_points, o, stats);
}

Recognition Listen(const Map& map, const Options& options) {
  const Pcm16 audio = ReadCommandWav(options.voice, options.speech.max_seconds);
  Recognizer recognizer(map.places, options.speech);
  return recognizer.Recognize(audio);
}

RouteResult PlanRoute(const Map& map, const planning::Costmap& costmap, const Options& options,
                      const Recognition* heard) {
  RouteResult r;
  // Start.
  if (options.from.empty()) {
    if (map.trajectory.empty()) {
      throw Error("no --from and the bundle has no trajectory.tum to start from");
    }
    r.start = map.trajectory.back();
    r.start_source = "trajectory";
  } else if (const auto pose = ParseXYYaw(options.from)) {
    r.start = *pose;
    r.start_source = "pose";
  } else {
    const DestinationMatch m = MatchDestination(options.from, map.places);
    const Eigen::Vector3d& p = map.marker_positions[m.index];
    r.start = {p.x(), p.y(), 0.0};
    r.start_source = "marker";
  }
  const auto [start_cell, start_snap_m] = StartCell(costmap, r.start.translation(), options);
  r.start_cell_m = costmap.frame.Center(start_cell);
  r.start_snap_m = start_snap_m;
  // Destination.
  std::string query = options.to;
  if (!options.voice.empty()) {
    r.recognition = heard != nullptr ? *heard : Listen(map, options);
    const VoiceCandidate& c =
        AcceptedCandidate(*r.recognition, map.places, options.speech, options.voice);
    r.recognised_text = c.text;
    r.destination_source = "voice";
    r.match = DestinationMatch{c.place, c.term, "voice", 0};
    r.marker_name = map.marker_names[c.place];
    r.target_m = map.marker_positions[c.place].head<2>();
  } else if (const auto xy = ParseXY(query)) {
    r.target_m = *xy;
    r.destination_source = "coordinates";
  } else {
    r.match = MatchDestination(query, map.places);
    r.marker_name = map.marker_names[r.match->index];
    r.target_m = map.marker_positions[r.match->index].head<2>();
    if (r.destination_source.empty()) r.destination_source = "text";
  }
  const std::string what = r.marker_name.empty()
                               ? "the point " + PointText(r.target_m)
                               : "'" + r.marker_name + "' at " + PointText(r.target_m);
  if (!costmap.frame.Contains(costmap.frame.CellAt(r.target_m))) {
    throw Error("the destination " + what + " is outside the grid");
  }
  const std::vector<uint8_t> reachable =
      planning::ReachableFrom(costmap, start_cell, options.planner.max_cost);
  const double res = costmap.frame.resolution_m;
  const double inscribed = options.costmap.InscribedRadius(res);
  const uint8_t goal_cost =
      std::min(options.planner.max_cost,
               options.costmap.CostAtDistance(inscribed + options.goal_margin_m, res));
  auto goal = planning::FindGoalCell(costmap, r.target_m, reachable, goal_cost, options.goal);
  r.goal_margin_kept = goal.has_value();
  if (!goal && goal_cost < options.planner.max_cost) {
    goal = planning::FindGoalCell(costmap, r.target_m, reachable, options.planner.max_cost,
                                  options.goal);
  }
  if (!goal) {
    throw Error("the destination " + what + " is unreachable from the start " +
                PointText(r.start_cell_m) + ": no free cell within " +
                Fixed(options.goal.max_distance_m, 2) + " m of it connects to the start for a " +
                Fixed(options.costmap.footprint_radius_m, 2) +
                " m footprint (closed wall or door, or a passage too narrow)");
  }
  r.goal_cell_m = costmap.frame.Center(goal->cell);
  r.goal_distance_m = goal->distance_m;
  const auto path = planning::PlanPath(costmap, start_cell, goal->cell, options.planner);
  if (!path) throw Error("internal: the goal was reachable but no path was found");
  r.grid_path = *path;
  const uint8_t path_cost =
      std::min(options.planner.max_cost,
               options.costmap.CostAtDistance(inscribed + options.path_margin_m, res));
  const std::vector<Eigen::Vector2d> smooth =
      planning::ShortenPath(costmap, planning::CellCenters(costmap.frame, path->cells), path_cost);
  r.length_m = planning::PolylineLength(smooth);
  r.cost = planning::PolylineCost(costmap, smooth, options.planner);
  for (size_t i = 0; i < smooth.size(); ++i) {
    double yaw;
    if (smooth.size() == 1) {
      yaw = r.start.yaw;
    } else {
      const Eigen::Vector2d d =
          i + 1 < smooth.size() ? smooth[i + 1] - smooth[i] : smooth[i] - smooth[i - 1];
      yaw = std::atan2(d.y(), d.x());
    }
    r.poses.push_back({smooth[i].x(), smooth[i].y(), yaw});
  }
  return r;
}

Json PathJson(const RouteResult& r, const Map& map, const Options& options) {
  Json poses = Json::array();
  for (const Pose2& p : r.poses) poses.push_back({p.x, p.y, p.yaw});
  Json destination = {{"source", r.destination_source},
                      {"query", options.voice.empty() ? options.to : r.recognised_text},
                      {"target", {r.target_m.x(), r.target_m.y()}}};
  if (r.match) {
    destination["marker"] = {{"name", r.marker_name},
                             {"matched_term", r.match->matched_term},
                             {"match", r.match->tier},
                             {"edit_distance", r.match->edit_distance}};
  } else {
    destination["marker"] = nullptr;
  }
  if (!r.recognised_text.empty()) destination["recognised_text"] = r.recognised_text;
  if (r.recognition) {
    destination["voice"] = RecognitionJson(*r.recognition, map.places, options.speech);
  }
  return Json{{"format", kPathFormat},
              {"version", kPathVersion},
              {"frame", "map"},
              {"units", {{"length", "m"}, {"angle", "rad"}}},
              {"start",
               {{"source", r.start_source},
                {"pose", {r.start.x, r.start.y, r.start.yaw}},
                {"cell_center", {r.start_cell_m.x(), r.start_cell_m.y()}},
                {"snap_distance_m", r.start_snap_m}}},
              {"destination", destination},
              {"goal",
               {{"cell_center", {r.goal_cell_m.x(), r.goal_cell_m.y()}},
                {"distance_from_target_m", r.goal_distance_m},
                {"margin_kept", r.goal_margin_kept}}},
              {"planner", options.planner.astar ? "astar" : "dijkstra"},
              {"poses", poses},
              {"length_m", r.length_m},
              {"cost", r.cost},
              {"grid_path",
               {{"cells", r.grid_path.cells.size()},
                {"length_m", r.grid_path.length_m},
                {"cost", r.grid_path.cost},
                {"expanded", r.grid_path.expanded}}},
              {"costmap",
               {{"grid_lethal_cells", r.costmap_stats.grid_lethal_cells},
                {"cloud_points_in_band", r.costmap_stats.cloud_points_in_band},
                {"cloud_lethal_cells", r.costmap_stats.cloud_lethal_cells}}}};
}

const cli::OptionTable<Options>& OptionTable() {
  using T = cli::OptionTable<Options>;
  using planning::CostmapOptions;
  static const T table = {
      {"to", "--to", &Options::to, "Destination: a marker name or alias, or X,Y in metres"},
      {"from", "--from", &Options::from,
       "Start: a marker name, or X,Y,YAW (m, rad); default: the trajectory's last pose"},
      {"voice", "--voice", &Options::voice,
       "Spoken destination, 16 kHz mono 16-bit PCM WAV (\"take me to the <name>\", the name "
       "alone, ...); refused below the confidence thresholds",
       cli::kGivenInManifest, CLI::ExistingFile},
      {"confirm", "--confirm", &Options::confirm,
       "Print the destination understood and wait for yes/no on stdin (or --confirm-voice) "
       "before planning is written out",
       cli::kOnOff},
      {"", "--confirm-voice", &Options::confirm_voice,
       "With --confirm: the spoken answer (yes/no) as a second WAV instead of stdin",
       cli::kNotInManifest, CLI::ExistingFile},
      {"max_gap_per_frame", "--voice-max-gap",
       T::Member(&Options::speech, &VoiceOptions::max_gap_per_frame),
       "Refuse an utterance whose best marker explains the destination words this much worse "
       "than free phones (log units per frame; default chosen on the development set)"},
      {"min_margin_per_frame", "--voice-min-margin",
       T::Member(&Options::speech, &VoiceOptions::min_margin_per_frame),
       "Refuse (as ambiguous) when the best marker beats the second by less than this (log "
       "units per frame; default chosen on the development set)"},
      {"frequency_warp", "--voice-frequency-warp",
       T::Member(&Options::speech, &VoiceOptions::frequency_warp),
       "Frequency warp of the speech front end (pocketsphinx inverse_linear; 1 = none, the "
       "default)",
       cli::kValue, CLI::Range(0.5, 2.0)},
      {"second_frequency_warp", "--voice-second-warp",
       T::Member(&Options::speech, &VoiceOptions::second_frequency_warp),
       "A second front end's frequency warp: accepted only when both hear the same marker (0 = "
       "one front end; default chosen on the development set)",
       cli::kValue, CLI::Range(0.0, 2.0)},
      {"", "--voice-max-seconds", T::Member(&Options::speech, &VoiceOptions::max_seconds),
       "Longest recording accepted, s (longer ones are refused from the WAV header)",
       cli::kNotInManifest, CLI::PositiveNumber},
      {"", "--speech-model", T::Member(&Options::speech, &VoiceOptions::model_dir),
       "PocketSphinx model folder (en-us/ and cmudict-en-us.dict)", cli::kNotInManifest},
      {"use_cloud", "--cloud", &Options::use_cloud,
       "Add the cloud's obstacle points to the costmap (--no-cloud: ignore them)", cli::kOnOff},
      {"unknown", "--unknown", &Options::unknown, "Unknown space: lethal, free or cost",
       cli::kValue, CLI::IsMember({"lethal", "free", "cost"})},
      {"footprint_radius_m", "--footprint-radius",
       T::Member(&Options::costmap, &CostmapOptions::footprint_radius_m),
       "Wheelchair footprint radius, m", cli::kValue, CLI::Range(0.0, 5.0)},
      {"footprint_padding_m", "--footprint-padding",
       T::Member(&Options::costmap, &CostmapOptions::footprint_padding_m),
       "Added to the radius, m (negative: one cell diagonal, exact for the disc)"},
      {"inflation_radius_m", "--inflation-radius",
       T::Member(&Options::costmap, &CostmapOptions::inflation_radius_m),
       "Distance from obstacles where the cost reaches 0, m", cli::kValue, CLI::Range(0.0, 20.0)},
      {"cost_scaling_factor", "--cost-scaling",
       T::Member(&Options::costmap, &CostmapOptions::cost_scaling_factor),
       "Exponential decay of the inflation cost, 1/m", cli::kValue, CLI::PositiveNumber},
      {"unknown_cost", "--unknown-cost",
       T::Member(&Options::costmap, &CostmapOptions::unknown_cost),
       "Cost of unknown cells with --unknown cost (1..252)", cli::kValue, CLI::Range(1, 252)},
      {"obstacle_min_z_m", "--obstacle-min-z",
       T::Member(&Options::costmap, &CostmapOptions::obstacle_min_z_m),
       "Cloud obstacle points below this height are ignored, m"},
      {"obstacle_max_z_m", "--obstacle-max-z",
       T::Member(&Options::costmap, &CostmapOptions::obstacle_max_z_m),
       "Cloud obstacle points above this height are ignored, m"},
      {"astar", "--astar", T::Member(&Options::planner, &planning::PlannerOptions::astar),
       "Plan with A* instead of Dijkstra (same optimal cost)", cli::kOnOff},
      {"cost_weight", "--cost-weight",
       T::Member(&Options::planner, &planning::PlannerOptions::cost_weight),
       "Weight of the inflation cost in the step cost (0: shortest)", cli::kValue,
       CLI::NonNegativeNumber},
      {"goal_max_distance_m", "--goal-max-distance",
       T::Member(&Options::goal, &planning::GoalSearchOptions::max_distance_m),
       "Farthest a goal cell may be from its marker (path distance), m", cli::kValue,
       CLI::PositiveNumber},
      {"goal_margin_m", "--goal-margin", &Options::goal_margin_m,
       "The goal keeps this much more than the footprint from mapped obstacles when it can, m "
       "(map error: supports the sensors miss)",
       cli::kValue, CLI::Range(0.0, 2.0)},
      {"path_margin_m", "--path-margin", &Options::path_margin_m,
       "Segments of the shortened path keep this much more than the footprint from mapped "
       "obstacles where the planned path did, m",
       cli::kValue, CLI::Range(0.0, 2.0)},
      {"", "--gltf", &Options::gltf, "Also write map.glb with the path layer",
       cli::kOnOff | cli::kNotInManifest}};
  return table;
}

void Run(const Options& options, Progress& progress) {
  if (options.to.empty() == options.voice.empty()) {
    throw UsageError("give exactly one of --to NAME|X,Y and --voice WAV");
  }
  if (!options.confirm_voice.empty() && !options.confirm) {
    throw UsageError("--confirm-voice needs --confirm");
  }
  ParseUnknown(options.unknown);
  const Map map = LoadMap(options.bundle, options.use_cloud);
  planning::CostmapStats stats;
  const planning::Costmap costmap = MakeCostmap(map, options, &stats);
  RouteResult r = PlanRoute(map, costmap, options);
  r.costmap_stats = stats;
  if (options.confirm) {
    std::string question = r.marker_name.empty() ? "the point " + PointText(r.target_m)
                                                 : "the " + NormalizeName(r.marker_name);
    question[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(question[0])));
    if (!r.recognised_text.empty()) question = "heard \"" + r.recognised_text + "\": " + question;
    question += "?";
    if (!AskYesNo(question, options.confirm_voice, options.speech,
                  options.confirm_input ? *options.confirm_input : std::cin,
                  options.confirm_output ? *options.confirm_output : std::cout)) {
      throw Error("destination " +
                  (r.marker_name.empty() ? PointText(r.target_m) : "'" + r.marker_name + "'") +
                  " not confirmed (answer: no): nothing routed");
    }
  }

  EnsureWritableDirectory(options.out);
  WriteJsonFile(options.out / "path.json", PathJson(r, map, options));
  WritePreview(options.out / "route.png", map, costmap, r);
  grid::Costmap nav2_costmap;
  nav2_costmap.geometry = {map.frame.resolution_m, map.frame.origin_m, map.frame.width,
                           map.frame.height};
  nav2_costmap.costs = costmap.costs;
  grid::WriteCostmap(nav2_costmap, options.out, "costmap");
  Manifest manifest;
  manifest.format = kManifestFormat;
  manifest.version = kManifestVersion;
  manifest.tool = "strata-route";
  manifest.tool_version = kVersion;
  for (const fs::path& input : map.inputs) {
    manifest.AddInput(options.out, input, input.filename().string());
  }
  if (!options.voice.empty()) manifest.AddInput(options.out, options.voice, "voice");
  if (!options.confirm_voice.empty()) {
    manifest.AddInput(options.out, options.confirm_voice, "confirm_voice");
  }
  manifest.options = OptionTable().ToJson(options);
  manifest.units = {{"length", "m"}, {"angle", "rad"}};
  manifest.frames = {{"path", "map"}};
  manifest.AddFile(options.out, "path", "path.json");
  manifest.AddFile(options.out, "preview", "route.png");
  manifest.AddFile(options.out, "costmap_image", "costmap.pgm");
  manifest.AddFile(options.out, "costmap", "costmap.yaml");
  if (options.gltf) {
    WriteRouteScene(options.out / "map.glb", map, r);
    manifest.AddFile(options.out, "scene", "map.glb");
  }
  WriteManifest(options.out, manifest);
  progress.Finish();
}

}  // namespace strata::route
