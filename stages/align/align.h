#pragma once
// strata-align --session LOG GRAPH [--session LOG GRAPH]... --out DIR: where each later session
// lies in the map of the earlier ones, with no initial guess (spec: stages/align/README.md).
//
//  - Each session's keyframes (its optimised graph's nodes, ids = scan indices of its log) make
//    submaps: runs of consecutive keyframes whose scans, placed by the session's own poses in the
//    frame of the middle keyframe (the anchor), form one point set.
//  - The first session's frame is the map frame. Each later session is searched against the
//    union of the sessions aligned before it: one likelihood field of all their scans in the map
//    frame, and every submap of the new session matched on it by branch and bound over the whole
//    field and every heading (core/scan_matching/global_search.h), then refined by Ceres.
//  - Verification by agreement (core/scan_matching/consensus.h): the transform map_from_session
//    at least `min_support` submaps place themselves by, unrivalled by another such transform;
//    then every other submap is searched near where that transform puts it. The transform is
//    fitted to all the agreeing submaps, with its covariance.
//  - DIR is the joint graph (strata.posegraph v1, for strata-optimize): every aligned session's
//    nodes moved into the map frame, ids session * 2^32 + local id, all their own edges, and one
//    switchable loop edge per agreeing submap (from the earlier map's nearest node to the
//    submap's anchor); align.json (strata.align v1) lists the sessions and every candidate with
//    why it was accepted or rejected. A session that agrees with nothing is left out.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/options.h"
#include "types/pose2.h"

namespace strata::align {

inline constexpr const char* kAuditFormat = "strata.align";
inline constexpr int kAuditVersion = 1;
inline constexpr const char* kAuditRole = "align";
inline constexpr const char* kAuditFileName = "align.json";
// Joint node id = session index * kSessionIdStride + local id, local id in [0, kSessionIdStride).
inline constexpr int64_t kSessionIdStride = int64_t{1} << 32;

struct SessionInput {
  std::filesystem::path log;    // the session's strata log folder
  std::filesystem::path graph;  // its optimised graph (strata.posegraph folder, work/optimize)
};

struct Options {
  std::vector<SessionInput> sessions;  // the first one's frame is the map frame
  std::filesystem::path out;           // joint graph folder; its manifest is written last
  int submap_nodes = 60;               // keyframes per submap, at most...
  double submap_length_m = 8.0;        // ...and at most this much trajectory
  double max_range_m = 20.0;           // beams beyond are not used, metres
  double resolution_m = 0.05;          // map likelihood field cell, metres
  double sigma_m = 0.05;               // likelihood field kernel, metres
  double max_gap_m = 0.5;              // consecutive beam points closer are joined in the field
  int branch_and_bound_depth = 7;      // levels of the multi-resolution stack
  // The global search runs on a coarser field (fewer cells, headings and points: 16 to 32 times
  // less work), its best pose then searched again on the fine field nearby and refined there.
  double global_resolution_m = 0.1;  // coarse likelihood field cell, metres
  double global_sigma_m = 0.1;       // coarse likelihood field kernel, metres
  double global_voxel_m = 0.2;       // thinning of a submap's points for the global search
  double search_voxel_m = 0.1;       // thinning for the searches on the fine field, metres
  double refine_voxel_m = 0.05;      // thinning for the refinement and the score, metres
  double angular_step_rad = 0.0;     // global search's heading step (0: one coarse cell at the
                                     // submap's farthest point)
  int min_points = 100;              // submaps with fewer refinement points are not searched
  double min_score = 0.55;           // candidates scoring below are rejected
  double min_hit_ratio = 0.5;        // fraction of points within ~1.2 sigma of a surface
  double degenerate_ratio = 0.15;    // Hessian eigenvalue ratio below which a fit is degenerate
  int query_stride = 3;              // once aligned, every n-th keyframe searched near its place
                                     // for more inter-session edges (0: none)
  int min_support = 3;               // submaps that must agree on a transform (N)
  double consistency_m = 0.3;        // agreement: an anchor placed this near its match...
  double consistency_rad = 0.05;     // ...and this near in heading,
  double consistency_per_m = 0.02;   // plus this per metre of the session's trajectory from
  double consistency_rad_per_m = 0.002;  // where the transform was found (rad/m: its own drift)
  double max_consistency_m = 1.0;        // up to these
  double max_consistency_rad = 0.15;
  double local_window_m = 0.5;      // the other submaps searched this near the agreed place
  double local_window_rad = 0.1;    // ...and within this of its heading
  double information_scale = 0.05;  // fit curvature -> information (as strata-loopclose)
  int threads = 1;                  // submaps matched in parallel; outputs do not depend on it
};

struct Candidate {
  int session = 0;
  int submap = 0;
  int64_t anchor = 0;           // local node id of the submap's anchor
  int64_t first = 0, last = 0;  // local node ids of its first and last keyframes
  // "global" (a submap over the whole map, every heading), "local" (a submap near the agreed
  // place) or "keyframe" (one keyframe's scan near the agreed place; `submap` indexes the
  // queries, every query_stride-th keyframe)
  std::string search;
  Pose2 session_from_anchor;  // the session's own pose of the anchor
  double travel_m = 0.0;      // the anchor's trajectory length from the session's start
  bool found = false;         // a pose scoring min_score or more was found
  Pose2 map_from_anchor;      // the refined match
  double score = 0.0;
  double hit_ratio = 0.0;
  bool degenerate = false;
  Eigen::Matrix3d information = Eigen::Matrix3d::Zero();  // map frame (x, y, yaw) of the anchor
  int support = 0;  // global candidates: how many candidates its transform agrees with
  bool accepted = false;
  std::string reason;
  int64_t scored = 0;  // branch-and-bound candidates scored
};

struct SessionResult {
  int index = 0;
  std::filesystem::path log, graph;
  int nodes = 0, submaps = 0;
  bool aligned = false;
  std::string reason;
  Pose2 map_from_session;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  int support = 0;  // agreeing submaps
  int inter_session_edges = 0;
};

struct Result {
  std::vector<SessionResult> sessions;
  std::vector<Candidate> candidates;
};

// The options of the outputs, each with its flag and its key in the manifest's (and align.json's)
// "options"; the sessions, --out and --threads are not in it.
const cli::OptionTable<Options>& OptionTable();

// Reads every session, aligns them and writes DIR. Throws Error (naming the file) on bad input
// and UsageError on bad options, before writing anything.
Result Run(const Options& options, const std::string& tool);

}  // namespace strata::align
