strata_library(strata_match_visual SOURCES visual_match.cc
  DEPS strata_common strata_visual_pair strata_format_features strata_format_posegraph)
strata_test(visual_match_test SOURCES visual_match_test.cc
  DEPS strata_match_visual strata_extract strata_rgbd_testing strata_posegraph_solver
       strata_format_trajectory
  LABELS realdata e2e)
