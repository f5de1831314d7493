# The laser loop closer is this folder's library; other sensors (e.g. visual/) are sub-folders
# with their own libraries, added before the tool so main.cc can link them.
strata_library(strata_loopclose
  SOURCES loopclose.cc submaps.cc candidates.cc matching.cc acceptance.cc
          revisits.cc
  DEPS strata_common strata_geometry strata_scan_matching strata_format_keyframes strata_format_log
       strata_format_posegraph strata_posegraph_solver strata_truth)
strata_add_modules()
strata_tool(loopclose SOURCES main.cc DEPS strata_loopclose strata_loopclose_visual)
strata_test(loopclose_test SOURCES loopclose_test.cc DEPS strata_loopclose strata_match LABELS unit e2e)
