strata_library(strata_align
  SOURCES align.cc session.cc search.cc audit.cc
  DEPS strata_common strata_scan_matching strata_format_log strata_format_posegraph)
strata_tool(align SOURCES main.cc DEPS strata_align)
strata_test(align_test SOURCES align_test.cc DEPS strata_align LABELS unit e2e)
