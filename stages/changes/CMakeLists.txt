strata_library(strata_changes SOURCES changes.cc
  DEPS strata_common strata_format_grid strata_format_changes)
strata_tool(changes SOURCES main.cc DEPS strata_changes)
strata_test(changes_test SOURCES changes_test.cc DEPS strata_changes opencv_core opencv_imgcodecs
  LABELS unit)
