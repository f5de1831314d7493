#pragma once
// strata-loopclose GRAPH LOG --out DIR: loop closures for a front-end pose graph.
//
// Laser mode (this library), after Cartographer's global SLAM (Hess et al. 2016, V.C):
//  - submaps: runs of `submap_nodes` consecutive keyframes; each submap's scans, placed by the
//    current (front-end) poses in the frame of its middle node (the anchor), make a likelihood
//    field and its multi-resolution stack (built on demand, a few kept in a cache);
//  - candidates: for every `query_stride`-th node, the earlier submaps (at least min_travel_m of
//    trajectory away) whose centre lies within the search radius of the node's current pose,
//    found through a uniform-grid spatial index (not all pairs). The radius models the drift:
//    base_radius_m + radius_per_m x the trajectory length between the submap and the node,
//    capped at max_radius_m; the yaw window grows the same way;
//  - each candidate is matched by branch and bound over that window, then refined by Ceres;
//  - acceptance: score >= min_score and hit ratio >= min_hit_ratio, and either a score of
//    strong_score or more, or agreement with another candidate nearby in the sequence (the
//    cycle through both loops and the front end closes within consistency_m / _rad);
//  - accepted loops become switchable loop edges anchor -> node; loops.json (format
//    "strata.loop_audit" v1) lists every candidate with its nodes, score, hit ratio and the
//    reason it was accepted or rejected.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "common/options.h"
#include "formats/log/log.h"
#include "formats/posegraph/posegraph.h"
#include "types/pose2.h"

namespace strata::loopclose {

inline constexpr const char* kAuditFormat = "strata.loop_audit";
inline constexpr int kAuditVersion = 1;

struct LaserOptions {
  int submap_nodes = 20;            // keyframes per submap, at most...
  double submap_length_m = 0.0;     // ...and at most this much trajectory (0: no limit)
  double max_range_m = 20.0;        // beams beyond are not used, metres
  double resolution_m = 0.05;       // likelihood field cell size, metres
  double sigma_m = 0.05;            // likelihood field kernel, metres
  double max_gap_m = 0.5;           // consecutive beam points closer are joined in the field
  int branch_and_bound_depth = 7;   // levels of the multi-resolution stack
  double search_voxel_m = 0.1;      // thinning of the query scan for the search, metres
  double refine_voxel_m = 0.05;     // thinning of the query scan for the refinement, metres
  int query_stride = 3;             // every n-th keyframe is a query
  double min_travel_m = 10.0;       // submaps less than this trajectory length away are skipped
  double base_radius_m = 1.0;       // search radius without drift, metres
  double radius_per_m = 0.02;       // radius growth per metre of trajectory between the two
  double max_radius_m = 5.0;        // search radius cap, metres
  double base_angle_rad = 0.1;      // yaw window without drift, radians
  double angle_per_m = 0.002;       // yaw window growth per metre of trajectory, rad/m
  double max_angle_rad = 0.5;       // yaw window cap, radians
  double angular_step_rad = 0.004;  // search step (0: one cell at the farthest point)
  // Per visit of the place (a run of consecutive submaps within the radius), this many best
  // ranked are searched (0: every one): every pass the drift allows, none searched many times.
  int submaps_per_visit = 0;
  int max_candidates_per_query = 3;  // (0: every one) the best ranked are searched, ranked by
  // distance + this x the part of the drift radius (base + growth x travel) beyond max_radius_m:
  // the log's far past (the true pose ever more often outside the capped window: the costliest
  // searches, and the most failing) gives way to nearly as near later passes, so the cost per
  // query does not grow with the length of the log (0: by distance alone)
  double uncovered_drift_weight = 1.0;
  double min_score = 0.55;     // candidates scoring below are rejected
  double min_hit_ratio = 0.5;  // fraction of points within ~1.2 sigma of a surface
  double strong_score = 0.70;  // accepted without a consistent partner...
  // ...when its search radius is at most this, metres (0: any): a wide window offers more
  // look-alike places, so a loop found in one needs a consistent partner
  double strong_max_radius_m = 0.0;
  int consistency_nodes = 30;        // partners: both ends within this many keyframes...
  bool independent_partners = true;  // ...and another query and another submap
  double consistency_m = 0.3;        // cycle translation tolerance, metres
  double consistency_rad = 0.05;     // cycle rotation tolerance, radians
  double information_scale = 0.05;   // fit curvature -> information
  double degenerate_ratio = 0.15;    // Hessian eigenvalue ratio below which a match is degenerate
  // Degenerate (corridor) loops are ambiguous along the corridor's axis: "weak-axis" keeps them
  // with no information along that axis (the rest of the graph places the pose there), their
  // consistency checked across it only; "reject" drops them; "accept" keeps them as they are.
  std::string degenerate = "weak-axis";
  // Weak-axis degenerate loops are checked across the corridor only, so a parallel corridor can
  // look consistent: they need this many consistent partners, whatever their score.
  int degenerate_min_partners = 2;
  // Searches: each after the first starts from the poses the graph optimised with the loops
  // found so far takes, and adds the loops of the queries still without one (Cartographer closes
  // loops as it goes; offline, the front end's drift would otherwise hide the places it revisits
  // beyond the capped windows).
  int passes = 2;
  int cache_submaps = 8;  // multi-resolution stacks kept in memory (per thread)
  int threads = 1;        // candidates matched in parallel; the output does not depend on it
};

struct Options {
  std::filesystem::path graph;  // front-end graph folder (strata-match)
  std::filesystem::path log;    // the log it was built from
  std::filesystem::path out;    // folder to write; its manifest is written last
  std::string sensor = "auto";  // laser|visual|auto (main.cc: visual on an extract folder)
  LaserOptions laser;
};

struct Candidate {
  int64_t query = 0;            // node id
  int submap = 0;               // submap index
  int64_t anchor = 0;           // node id of the submap's anchor
  int64_t first = 0, last = 0;  // node ids of the submap's first and last keyframes
  Pose2 initial;                // anchor_from_query from the current estimate
  double radius_m = 0.0;        // search window
  double angle_rad = 0.0;
  bool found = false;  // a pose above min_score in the window
  Pose2 measured;      // anchor_from_query after refinement
  double score = 0.0;  // at the refined pose (nearest cell, like the search)
  double hit_ratio = 0.0;
  bool degenerate = false;
  Eigen::Vector2d weak_axis = Eigen::Vector2d::Zero();    // degenerate: unit, the anchor's frame
  Eigen::Matrix3d information = Eigen::Matrix3d::Zero();  // over the g2o error (query frame)
  int consistent_partners = 0;
  bool accepted = false;
  std::string reason;
  int64_t scored = 0;  // branch-and-bound candidates scored
  int pass = 1;        // the search that made it (LaserOptions::passes)
};

struct LaserResult {
  posegraph::Graph graph;     // input graph plus the accepted loop edges
  posegraph::Graph searched;  // the poses the last pass searched from (its candidates' frame)
  std::vector<Candidate> candidates;
  int accepted = 0;
};

// Finds, checks and adds loop closures (node ids = scan indices of `scans`).
LaserResult CloseLoops(const posegraph::Graph& graph, const log::LaserCalibration& laser,
                       const std::vector<log::LaserScan>& scans, const LaserOptions& options);

// Reads the graph and the log, closes loops, writes the graph folder and loops.json.
LaserResult Run(const Options& options, const std::string& tool);

// The laser options but threads: flag, help and key in the manifest's options.laser (this order).
const cli::OptionTable<LaserOptions>& LaserOptionTable();

}  // namespace strata::loopclose
