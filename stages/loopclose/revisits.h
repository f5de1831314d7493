#pragma once
// The laser loop closer against the log's ground truth (simulated logs): every true revisit (a
// keyframe within 1 m and 30 degrees of an earlier one, more than 10 m of travel back) either has
// an accepted loop near it or is listed with why it has none; every accepted loop is checked
// against the true relative pose (recall and precision of the loop closer).
#include <cstdint>
#include <string>
#include <vector>

#include "common/manifest.h"
#include "formats/trajectory/tum.h"
#include "stages/loopclose/loopclose.h"
#include "stages/loopclose/submaps.h"

namespace strata::loopclose {

// An accepted loop covers a revisit when its query is within this many keyframes of the
// revisiting keyframe and its submap's keyframes reach within this many of the earlier one.
inline constexpr int kRevisitNearKeyframes = 5;
// An accepted loop is false when its measurement is off the true anchor_from_query by more than
// this (translation across a degenerate loop's weak axis only).
inline constexpr double kFalseLoopM = 0.3;
inline constexpr double kFalseLoopRad = 0.1;

struct MissedRevisit {
  int64_t query = 0;    // node id of the revisiting keyframe
  int64_t earlier = 0;  // node id of the nearest earlier keyframe of the same place
  double distance_m = 0.0, yaw_rad = 0.0;
  std::string why;
};

struct LoopError {
  int64_t query = 0, anchor = 0;
  double error_m = 0.0, error_rad = 0.0;  // measured against the true anchor_from_query
};

struct RevisitAudit {
  size_t revisits = 0;  // keyframes that truly revisit an earlier place
  size_t covered = 0;   // of those, with an accepted loop near them
  double recall = 0.0;  // covered / revisits (1 without revisits)
  int accepted = 0;     // accepted loops checked against the truth
  std::vector<LoopError> false_loops;
  double max_error_m = 0.0, max_error_rad = 0.0;  // over the accepted loops that are not false
  std::vector<MissedRevisit> missed;
};

// `truth` is the log's ground-truth trajectory (map_from_base), sampled at the keyframes' stamps
// (keyframes without a stamp, or outside the truth's stamps, are left out).
RevisitAudit AuditRevisits(const Keyframes& keyframes, const std::vector<Submap>& submaps,
                           const std::vector<Candidate>& candidates,
                           const trajectory::Trajectory& truth, const LaserOptions& options);

Json ToJson(const RevisitAudit& audit);

}  // namespace strata::loopclose
