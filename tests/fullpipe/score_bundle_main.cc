// fullpipe_score_bundle BUNDLE TRUTH_DIR [TRAJECTORY.tum ...]: prints a simulated log's bundle
// scored against the simulator's truth (bundle_score.h) as JSON, and the ATE of each further
// trajectory (e.g. the laser-only and RGB-D-only pipelines' on the same log). For bench/.
#include <iostream>

#include "tests/fullpipe/bundle_score.h"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: fullpipe_score_bundle BUNDLE TRUTH_DIR [TRAJECTORY.tum ...]\n";
    return 2;
  }
  try {
    const strata::fullpipe::BundleScore s = strata::fullpipe::ScoreBundle(argv[1], argv[2]);
    strata::Json j = {{"ate_rmse_m", s.ate_rmse_m},
                      {"markers_truth", s.markers_truth},
                      {"markers_within_0.1m", s.markers_within},
                      {"markers_spurious", s.markers_spurious},
                      {"marker_error_worst_m", s.marker_error_worst_m},
                      {"routed", s.routed},
                      {"worst_length_excess", s.worst_length_excess},
                      {"min_clearance_m", s.min_clearance_m},
                      {"detail", s.detail}};
    for (int k = 3; k < argc; ++k) {
      j["ate_rmse_m_of"][argv[k]] =
          strata::fullpipe::AteRmse(argv[k], std::string(argv[2]) + "/trajectory.tum");
    }
    std::cout << j.dump(2) << "\n";
  } catch (const std::exception& e) {
    std::cerr << "fullpipe_score_bundle: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
