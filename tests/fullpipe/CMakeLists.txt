# The full pipeline (laser + RGB-D + odometry) on short simulated logs: the fused cloud against
# the true world, visual constraints merged into the laser graph (issues 5 and 7).
strata_library(strata_fullpipe_truth SOURCES cloud_truth.cc
  DEPS strata_sim strata_eval strata_format_cloud strata_format_trajectory Eigen3::Eigen)
add_executable(fullpipe_score_cloud score_cloud_main.cc)
target_link_libraries(fullpipe_score_cloud PRIVATE strata_fullpipe_truth strata_common)
strata_test(fullpipe_test SOURCES fullpipe_test.cc
  DEPS strata_fullpipe_truth strata_eval strata_common LABELS e2e TIMEOUT 600)
# Issue 24: a simulated log's bundle scored against the truth (bench/fusion_matrix.sh).
strata_library(strata_fullpipe_score SOURCES bundle_score.cc
  DEPS strata_eval strata_route strata_format_grid strata_format_markers strata_format_trajectory)
add_executable(fullpipe_score_bundle score_bundle_main.cc)
target_link_libraries(fullpipe_score_bundle PRIVATE strata_fullpipe_score strata_common)
# Issue 24: false loops of both sensors injected into the fused graph.
strata_test(fusion_false_loops_test SOURCES false_loops_test.cc
  DEPS strata_eval strata_format_posegraph strata_format_trajectory strata_common
  LABELS e2e TIMEOUT 600)
