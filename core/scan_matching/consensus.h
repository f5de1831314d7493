#pragma once
// Verification of global matches by agreement: each submap of a session matched on the map gives
// a hypothesis of the rigid transform map_from_session; a transform is believed when at least N
// submaps place themselves where it puts them (consensus), and it is then estimated from all of
// them by weighted least squares, whose inverse normal matrix is its covariance.
#include <vector>

#include <Eigen/Core>

#include "types/pose2.h"

namespace strata::scan_matching {

// One submap's global match: where the map says its anchor is, and where its own session puts it.
struct PlacementHypothesis {
  Pose2 map_from_anchor;      // the match
  Pose2 session_from_anchor;  // the session's own (optimised) pose of the anchor
  // Information of the match over the anchor's map-frame (x, y, yaw).
  Eigen::Matrix3d information = Eigen::Matrix3d::Identity();
  double score = 0.0;
  double travel_m = 0.0;  // the anchor's trajectory length from the session's start
  // The transform this hypothesis alone implies: map_from_anchor * session_from_anchor^-1.
  Pose2 MapFromSession() const { return map_from_anchor * session_from_anchor.Inverse(); }
};

// A session's own map drifts: two of its submaps a long way apart along its trajectory are not
// placed exactly by one rigid transform (the joint optimisation bends them into place). The
// tolerances grow with the trajectory length between the anchor and where the transform was
// found, as strata-loopclose's search windows grow with the drift, up to a cap.
struct ConsensusOptions {
  double tolerance_m = 0.3;            // an anchor agrees when the transform puts it this near...
  double tolerance_rad = 0.05;         // ...and this near in heading to its match,
  double tolerance_per_m = 0.02;       // plus this per metre of trajectory between them,
  double tolerance_rad_per_m = 0.002;  // (radians per metre)
  double max_tolerance_m = 1.0;        // up to this
  double max_tolerance_rad = 0.15;
  int min_support = 3;  // hypotheses a transform needs
};

// Whether `map_from_session` puts the hypothesis' anchor within the tolerances of its match,
// `travel_m` metres of trajectory from where the transform was found.
bool Agrees(const Pose2& map_from_session, const PlacementHypothesis& h, double travel_m,
            const ConsensusOptions& options);
// The trajectory length from `h` to the nearest of `set`'s anchors.
double TravelFrom(const std::vector<PlacementHypothesis>& hypotheses, const std::vector<int>& set,
                  const PlacementHypothesis& h);

struct TransformFit {
  Pose2 map_from_session;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  // over (x, y, yaw) of map_from_session
};

// The transform minimising sum_k r_k^T Omega_k r_k over the chosen hypotheses, r_k the map-frame
// (x, y, yaw) error of the anchor it places against its match; Gauss-Newton from `initial`.
TransformFit FitTransform(const std::vector<PlacementHypothesis>& hypotheses,
                          const std::vector<int>& chosen, const Pose2& initial);

struct Consensus {
  // Support of the best transform: the hypotheses it agrees with (ascending indices), best first
  // by count, then by summed score, then by the lowest index.
  std::vector<int> support;
  TransformFit fit;  // fitted to `support`, refitted once on what the fit places (if more)
  // The largest support of a transform that disagrees with the best one (takes none of its
  // supporters): a second place the session could be.
  std::vector<int> rival;
  bool found() const { return !support.empty(); }
};

// The most supported transform among the hypotheses' own ones (every pair compared: the count is
// a few dozen), refitted on its support. Empty when there is no hypothesis.
Consensus FindConsensus(const std::vector<PlacementHypothesis>& hypotheses,
                        const ConsensusOptions& options);

}  // namespace strata::scan_matching
