#pragma once
// One session as strata-align reads it: its log's scans at its optimised graph's keyframes, and
// its submaps (runs of consecutive keyframes, their scans in the frame of the middle one).
#include <cstdint>
#include <filesystem>
#include <vector>

#include "core/scan_matching/points.h"
#include "formats/posegraph/posegraph.h"
#include "stages/align/align.h"

namespace strata::align {

struct Submap {
  size_t first = 0, last = 0;           // keyframe indices (inclusive)
  size_t anchor = 0;                    // keyframe index of the middle one
  scan_matching::Points global_points;  // every scan in the anchor's frame, global thinning
  scan_matching::Points search_points;  // the same, thinned for the searches on the fine field
  scan_matching::Points refine_points;  // the same, refinement thinning
};

struct Session {
  SessionInput input;
  std::filesystem::path log_manifest, graph_manifest;
  posegraph::Graph graph;                     // as read (SE(2))
  std::vector<int64_t> ids;                   // keyframes' local ids, ascending (= scan index)
  std::vector<double> travel_m;               // trajectory length from the first keyframe
  std::vector<Pose2> poses;                   // session_from_base of each keyframe
  std::vector<scan_matching::Points> points;  // each keyframe's scan, base frame
  std::vector<Submap> submaps;
  // Every query_stride-th keyframe's scan alone (first = last = anchor).
  std::vector<Submap> queries;
};

// Reads the log and the graph; throws Error naming the file when the log has no laser, the graph
// is not SE(2), a node id is outside [0, 2^32) or is not a scan of the log (index and stamp).
Session ReadSession(const SessionInput& input, const Options& options);

// Cuts the keyframes into submaps (options' nodes and length limits) and builds their points.
void BuildSubmaps(const Options& options, Session* session);

}  // namespace strata::align
