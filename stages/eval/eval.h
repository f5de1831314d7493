#pragma once
// strata-eval: the scorer every later issue is measured with. Library functions (tests call
// them in process); main.cc adds the subcommands
//
//   strata-eval ate EST.tum GT.tum [--sim3] [--max-dt S]        absolute trajectory error
//   strata-eval rpe EST.tum GT.tum [--delta S] [--max-dt S]     relative pose error
//   strata-eval relations TRAJ.tum FILE.relations [--max-dt S] [--stamp-offset S]
//   strata-eval graph GRAPH [--solution G]                      g2o χ² and SE-Sync F
//   strata-eval grid A.yaml B.yaml                              occupancy agreement
//   strata-eval markers EST.json REF.json                       marker position errors
//   strata-eval corrected TRAJ.tum RAW_LOG CORRECTED_LOG [--grid A.yaml --reference-grid B.yaml]
//                     ATE against a corrected CARMEN log of the same recording (corrected.h)
//   strata-eval crispness GRID.yaml TRAJ.tum LOG                grid crispness of a map
//
// each printing a JSON object on stdout ("format": "strata.metrics", "version": 1) and, with
// --out DIR, writing it to DIR/metrics.json (then DIR/manifest.json).
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "common/manifest.h"
#include "common/options.h"
#include "core/truth/trajectory_error.h"
#include "formats/grid/grid.h"
#include "formats/log/log.h"
#include "formats/markers/markers.h"
#include "formats/posegraph/posegraph.h"
#include "formats/trajectory/tum.h"

namespace strata::eval {

inline constexpr const char* kMetricsFormat = "strata.metrics";
inline constexpr int kMetricsVersion = 1;

// The trajectory errors (core/truth: the bundle reports them too).
using truth::Associate;
using truth::AteOptions;
using truth::AteResult;
using truth::ComputeAte;
using truth::ComputeRpe;
using truth::ErrorStats;
using truth::RpeOptions;
using truth::RpeResult;
using truth::Stats;

// A Kümmerle et al. 2009 relation: the motion from the pose at t1 to the pose at t2, in t1's frame.
struct Relation {
  double t1 = 0, t2 = 0;
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
};
// "t1 t2 x y z roll pitch yaw" per line (radians; R = Rz(yaw) Ry(pitch) Rx(roll)); '#' comments
// and blank lines skipped. Errors name FILE:LINE.
std::vector<Relation> ReadRelations(const std::filesystem::path& path);

struct RelationsOptions {
  double max_dt = 0.1;        // a relation's stamps must each have a pose this close
  double stamp_offset = 0.0;  // added to the trajectory's stamps before matching
};
struct RelationsResult {
  size_t relations = 0;
  size_t matched = 0;
  ErrorStats translation_m;    // |ε_trans|
  ErrorStats translation2_m2;  // ε_trans²
  ErrorStats rotation_deg;     // |ε_rot|, wrapped
  ErrorStats rotation2_deg2;   // ε_rot²
  // Beside the metric (which is unchanged): relations whose two stamps have the SAME nearest pose
  // score their whole motion whatever the estimate (x(t1)⁻¹ x(t2) = I).
  size_t same_pose = 0;               // matched relations with both ends at one pose
  ErrorStats floor_translation_m;     // per matched relation: ‖t(δ_ref)‖ if same pose, else 0
  ErrorStats floor_rotation_deg;      // per matched relation: angle(δ_ref) if same pose, else 0
  ErrorStats distinct_translation_m;  // |ε_trans| over the relations with distinct ends
  ErrorStats distinct_rotation_deg;   // |ε_rot| over the relations with distinct ends
};
// ε = δ_ref⁻¹ · (x(t1)⁻¹ x(t2)) with x the nearest pose; translational ‖t(ε)‖, rotational angle(ε).
// The floor is the score an exact trajectory sampled at the same poses would get: every relation
// with distinct ends could score 0, those with one pose at both ends cannot score below ‖δ_ref‖.
RelationsResult ScoreRelations(const trajectory::Trajectory& trajectory,
                               const std::vector<Relation>& relations,
                               const RelationsOptions& options);

struct GraphScore {
  size_t nodes = 0, edges = 0;
  double chi2 = 0;    // g2o χ²
  double sesync = 0;  // SE-Sync F
};
// Scores `graph`'s edges at the poses of `solution` (same ids; extra ids ignored) or, without a
// solution, at the graph's own poses. Throws Error naming the solution if a node is missing.
GraphScore ScoreGraph(const posegraph::Graph& graph, const posegraph::Graph* solution,
                      const std::filesystem::path& solution_name = {});

// Occupancy agreement: every cell of `a` is compared with the cell of `b` under its centre (so the
// grids may differ in origin and size; same resolution expected for a meaningful figure). A cell
// is free (0..25), occupied (65..100) or unknown (-1 or between), as nav2's map_saver thresholds.
// Also, with a tolerance of `tolerance_cells` (a square window): the share of b's occupied cells
// that have an occupied cell of a nearby (recall of a against the reference b) and the share of
// a's occupied cells that have one of b nearby (precision). The one grid comparison of the project
// (rasterize's tests and the laser pipeline tests use it too).
struct GridAgreement {
  size_t known_a = 0;     // cells known in a
  size_t known_both = 0;  // cells known in both
  size_t agree = 0;       // of those, same state
  size_t occupied_both = 0, occupied_either = 0;
  double agreement = 0;     // agree / known_both
  double occupied_iou = 0;  // occupied in both / occupied in either (among cells known in both)
  int tolerance_cells = 1;
  size_t occupied_a = 0, occupied_b = 0;  // occupied cells of each grid
  double occupied_recall = 0;     // b's occupied cells with an occupied cell of a within tolerance
  double occupied_precision = 0;  // a's occupied cells with an occupied cell of b within tolerance
};
// `a_from_b` maps b's frame into a's (an alignment of the two trajectories); identity when both
// grids share one map frame.
GridAgreement CompareGrids(const grid::OccupancyGrid& a, const grid::OccupancyGrid& b,
                           int tolerance_cells = 1,
                           const Eigen::Isometry2d& a_from_b = Eigen::Isometry2d::Identity());

// Marker position errors, matched by name: ‖p_estimate − p_reference‖.
struct MarkerErrors {
  size_t estimate = 0, reference = 0;
  std::vector<std::string> missing;  // reference names without an estimate
  ErrorStats position_m;
};
MarkerErrors CompareMarkers(const markers::MarkerSet& estimate,
                            const markers::MarkerSet& reference);

// Grid crispness: the distance, in cells, from every scan end point (a return within the range
// limits, placed by its scan's pose) to the nearest occupied cell of the grid (exact Euclidean
// distance between cell centres; 0 on an occupied cell). `map_from_base` holds one pose per scan
// with the scan's stamp (rasterize's trajectory.tum). End points outside the grid are counted.
struct CrispnessOptions {
  double max_range_m = 30.0;  // returns beyond are not scored (rasterize's default max range)
};
struct CrispnessResult {
  size_t scans = 0, points = 0, outside = 0, on_occupied = 0, occupied_cells = 0;
  double resolution_m = 0;
  ErrorStats distance_cells;  // its median is the crispness figure
};
CrispnessResult ComputeCrispness(const grid::OccupancyGrid& grid,
                                 const trajectory::Trajectory& map_from_base,
                                 const std::vector<log::LaserScan>& scans,
                                 const log::LaserCalibration& laser,
                                 const CrispnessOptions& options = {});

Json ToJson(const ErrorStats& s);
Json ToJson(const CrispnessResult& r);
Json ToJson(const GridAgreement& r);
Json ToJson(const MarkerErrors& r);
Json ToJson(const AteResult& r);
Json ToJson(const RpeResult& r);
Json ToJson(const RelationsResult& r);
Json ToJson(const GraphScore& r);

// Writes DIR/metrics.json then DIR/manifest.json (format "strata.metrics", version 1).
void WriteMetrics(const std::filesystem::path& dir, const Json& metrics,
                  const std::vector<std::filesystem::path>& inputs, const Json& options);

struct GridOptions {
  int tolerance_cells = 1;  // cells around an occupied cell searched for occupied recall/precision
};

// Each subcommand's options: flag, help and key in the manifest's "options" (in this order).
const cli::OptionTable<AteOptions>& AteOptionTable();
const cli::OptionTable<RpeOptions>& RpeOptionTable();
const cli::OptionTable<RelationsOptions>& RelationsOptionTable();
const cli::OptionTable<GridOptions>& GridOptionTable();
const cli::OptionTable<CrispnessOptions>& CrispnessOptionTable();

}  // namespace strata::eval
