# strata-merge: visual constraints (core/visual pairs) into the laser graph, before optimize.
strata_library(strata_merge SOURCES visual_merge.cc loop_fusion.cc fuse_loops.cc variance_components.cc
  DEPS strata_common strata_geometry strata_visual_pair strata_scan_matching
       strata_posegraph_solver strata_format_features strata_format_log strata_format_posegraph)
strata_tool(merge SOURCES main.cc DEPS strata_merge)
strata_test(visual_merge_test SOURCES visual_merge_test.cc DEPS strata_merge LABELS unit)
strata_test(loop_fusion_test SOURCES loop_fusion_test.cc DEPS strata_merge LABELS unit)
