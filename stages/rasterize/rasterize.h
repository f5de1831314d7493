#pragma once
// strata-rasterize GRAPH LOG --out DIR: the occupancy grid of a log along optimised poses.
//
// Every scan of the log is ray cast (Bresenham) into a log-odds grid from its pose: the cell of
// a return gains `log_odds_hit`, the cells the beam crossed gain `log_odds_miss`, each cell at
// most once per scan (a hit wins). Beams with no return (or beyond max_range_m) mark free space
// only, up to no_return_free_m. Scan poses: a keyframe's (graph node id = scan index, stamps
// checked) composed with the wheel odometry increment from the keyframe to the scan, so every
// scan is used; GRAPH may also be a TUM trajectory with a pose for every scan (e.g. a log's
// groundtruth.tum, for reference grids).
//
// Output: grid.pgm + grid.yaml (nav2 map_server, formats/grid), grid.exr (probability layer,
// -1 where unknown), costmap.pgm + costmap.yaml (nav2 costmap_2d costs, inflation by the
// wheelchair's radius, core/planning), trajectory.tum (every scan, the log's stamps), and
// manifest.json (format "strata.grid", version 1) last.
//
// Several sessions (strata-rasterize JOINT_GRAPH LOG_0 LOG_1 ...): GRAPH is a joint graph
// (strata-align, then strata-optimize) whose node id is session * 2^32 + scan index, session k
// being the k-th LOG. Every session's scans go into one grid in the joint graph's (session 0's)
// frame; trajectory.tum holds session 0's scans and trajectory.session<k>.tum session k's. A
// session with no node in the graph (one strata-align left unaligned) adds nothing and is
// listed as such in the manifest's "sessions".
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "common/options.h"
#include "formats/grid/grid.h"
#include "formats/log/log.h"
#include "types/pose2.h"

namespace strata::rasterize {

inline constexpr const char* kFormat = "strata.grid";
inline constexpr int kVersion = 1;

struct Options {
  std::filesystem::path graph;      // pose graph folder (optimize, loopclose, match) or a .tum file
  std::filesystem::path log;        // the log the graph was built from
  std::filesystem::path out;        // folder to write; its manifest is written last
  double resolution_m = 0.05;       // cell size, metres
  double max_range_m = 30.0;        // returns beyond are treated as no return, metres
  double no_return_free_m = 5.0;    // free space marked along a beam without return, metres
  double log_odds_hit = 0.85;       // log-odds added to a cell with a return (p 0.70)
  double log_odds_miss = -0.4;      // log-odds added to a cell a beam crossed (p 0.40)
  double log_odds_clamp = 5.0;      // |log-odds| limit, so cells can change their mind
  double margin_m = 1.0;            // border of unknown cells around what was seen, metres
  double robot_radius_m = 0.35;     // wheelchair footprint radius (costmap inscribed radius)
  double inflation_radius_m = 1.0;  // costs decay to 0 at this distance from obstacles
  double cost_scaling_factor = 3.0;  // exponential decay of the inflation cost, 1/m
  // The logs of sessions 1, 2, ... of a joint graph (`log` is session 0's).
  std::vector<std::filesystem::path> session_logs;
};

struct Beam {
  Eigen::Vector2d origin;  // laser position, map frame
  Eigen::Vector2d end;     // end of the beam, map frame
  bool hit = false;        // the end is a return (else free space only)
};

// The beams of one scan at map_from_base.
std::vector<Beam> ScanBeams(const log::LaserScan& scan, const log::LaserCalibration& laser,
                            const Pose2& map_from_base, const Options& options);

// Log-odds occupancy accumulated scan by scan.
class LogOddsGrid {
 public:
  LogOddsGrid(const grid::GridGeometry& geometry, const Options& options);
  // Ray casts the beams of one scan; returns the number of cells visited.
  int64_t AddScan(const std::vector<Beam>& beams);
  grid::OccupancyGrid Occupancy() const;  // -1 unknown, else round(100 p)
  grid::FloatLayer Probability() const;   // p, -1 unknown
  const grid::GridGeometry& geometry() const { return geometry_; }

 private:
  grid::GridGeometry geometry_;
  Options options_;
  std::vector<float> log_odds_;
  std::vector<uint8_t> observed_;
  std::vector<uint32_t> last_scan_;  // scan counter of the last update, for once-per-scan
  uint32_t scan_counter_ = 0;
};

// The extent of beams added one scan at a time (so a log's beams need not be held at once).
struct Bounds {
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector2d hi = Eigen::Vector2d::Constant(-std::numeric_limits<double>::infinity());
  void Add(const std::vector<Beam>& beams);
  // The smallest geometry (aligned to the resolution) holding every beam added, plus the margin.
  grid::GridGeometry Geometry(const Options& options) const;
};

// The smallest geometry (aligned to the resolution) holding every beam, plus the margin.
grid::GridGeometry BoundsOf(const std::vector<std::vector<Beam>>& scans, const Options& options);

// Pose of every scan: keyframe pose o (odometry at keyframe)^-1 o (odometry at scan); between
// keyframes without odometry, the pose is interpolated. Node ids must be scan indices with the
// scans' stamps (checked, Error naming `graph_name`).
std::vector<Pose2> ScanPoses(const std::vector<int64_t>& node_ids,
                             const std::vector<double>& node_stamps,
                             const std::vector<Pose2>& node_poses,
                             const std::vector<log::LaserScan>& scans,
                             const std::vector<log::OdometrySample>& odometry,
                             const std::filesystem::path& graph_name);

// Session k's trajectory file: trajectory.tum for session 0, trajectory.session<k>.tum after.
std::string SessionTrajectoryFile(size_t session);

// Grid comparison (occupancy agreement, occupied recall/precision): eval::CompareGrids.

struct Stats {
  int64_t scans = 0;
  int64_t rays = 0;
  int64_t cells_visited = 0;
};

// Reads the graph and the log, rasterises, writes the output folder.
// Every option with its flag, help and manifest key (main.cc's flags, the manifest's options).
const cli::OptionTable<Options>& OptionTable();

Stats Run(const Options& options, const std::string& tool);

}  // namespace strata::rasterize
