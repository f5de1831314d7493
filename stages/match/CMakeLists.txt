# The laser front end is this folder's library; other front ends (e.g. visual/) are sub-folders
# with their own libraries, added before the tool so main.cc can link them.
strata_library(strata_match SOURCES match.cc
  DEPS strata_common strata_geometry strata_scan_matching strata_format_keyframes strata_format_log
       strata_format_posegraph)
strata_add_modules()
strata_tool(match SOURCES main.cc DEPS strata_match strata_match_visual)
strata_test(match_test SOURCES match_test.cc DEPS strata_match LABELS unit e2e)
