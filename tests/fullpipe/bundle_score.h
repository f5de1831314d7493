#pragma once
// A simulated log's bundle scored against the simulator's truth as issue 24 asks (the e2e ward
// figures, for any route): the trajectory's ATE, the markers within 10 cm of the true centroids,
// and issue 8's routes (strata-route's planner to every marker, each path's clearance on the true
// obstacle grid and its length against the shortest footprint-safe path there).
#include <filesystem>
#include <string>

#include "common/manifest.h"

namespace strata::fullpipe {

struct BundleScore {
  double ate_rmse_m = 0;
  int markers_truth = 0;
  int markers_within = 0;    // within marker_limit_m of the true centroid
  int markers_spurious = 0;  // named after no object of the world
  double marker_error_worst_m = 0;
  int routed = 0;                  // markers a path was found to
  double worst_length_excess = 0;  // path length / shortest safe path on the true grid - 1
  double min_clearance_m = 1e9;    // least clearance of any path on the true obstacle grid
  Json detail;                     // per marker
};

// `bundle` a map bundle, `truth` the log's truth/ folder (trajectory.tum, markers.json,
// obstacles.yaml).
BundleScore ScoreBundle(const std::filesystem::path& bundle, const std::filesystem::path& truth,
                        double marker_limit_m = 0.1);

// ATE RMSE (m) of a TUM trajectory against another (SE(3) alignment, strata-eval's).
double AteRmse(const std::filesystem::path& estimate, const std::filesystem::path& truth);

}  // namespace strata::fullpipe
