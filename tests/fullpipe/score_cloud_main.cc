// fullpipe_score_cloud CLOUD.pcd WORLD.json ESTIMATE.tum TRUTH.tum [TOLERANCE_M]: prints the
// issue-5 acceptance-4 figures of a fused cloud against a simulated world (a log's
// truth/world.json) as JSON, after aligning the map frame by the estimated trajectory (e.g. the
// bundle's trajectory.tum) onto the true one (the log's groundtruth.tum).
#include <cstdio>
#include <iostream>
#include <string>

#include "common/manifest.h"
#include "tests/fullpipe/cloud_truth.h"

int main(int argc, char** argv) {
  if (argc < 5 || argc > 6) {
    std::cerr << "usage: fullpipe_score_cloud CLOUD.pcd WORLD.json ESTIMATE.tum TRUTH.tum "
                 "[TOLERANCE_M]\n";
    return 2;
  }
  try {
    const double tolerance = argc == 6 ? std::stod(argv[5]) : 0.05;
    const auto t = strata::fullpipe::ScoreCloud(strata::cloud::ReadPcd(argv[1]),
                                                strata::sim::LoadWorld(argv[2]), tolerance,
                                                strata::fullpipe::WorldFromMap(argv[3], argv[4]));
    const strata::Json j = {{"points", t.points},
                            {"tolerance_m", tolerance},
                            {"within_share", t.within_share},
                            {"median_distance_m", t.median_distance_m},
                            {"p95_distance_m", t.p95_distance_m},
                            {"labelled", t.labelled},
                            {"ground_precision", t.ground.precision()},
                            {"ground_recall", t.ground.recall()},
                            {"obstacle_precision", t.obstacle.precision()},
                            {"obstacle_recall", t.obstacle.recall()}};
    std::cout << j.dump(2) << "\n";
  } catch (const std::exception& e) {
    std::cerr << "fullpipe_score_cloud: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
