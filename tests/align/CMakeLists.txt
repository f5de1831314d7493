# Alignment of sessions (issue 17): simulated and real sessions through strata-align.
strata_test(align_ward_test SOURCES align_ward_test.cc
  DEPS strata_align strata_eval strata_format_posegraph strata_format_trajectory strata_common
  LABELS e2e TIMEOUT 600)
strata_test(align_other_world_test SOURCES align_other_world_test.cc
  DEPS strata_align strata_format_posegraph strata_common
  LABELS e2e TIMEOUT 600)
strata_test(cut_test SOURCES cut_test.cc DEPS strata_format_log LABELS e2e)
strata_test(align_carmen_test SOURCES align_carmen_test.cc
  DEPS strata_align strata_eval strata_format_grid strata_format_log strata_format_posegraph
       strata_format_trajectory strata_common
  LABELS realdata slow TIMEOUT 900)
strata_test(align_kidnap_test SOURCES align_kidnap_test.cc DEPS strata_common
  LABELS e2e realdata slow TIMEOUT 600)
add_dependencies(align_kidnap_test strata-import strata-match strata-loopclose strata-optimize
  strata-align strata-rasterize strata-bundle strata-eval strata-changes)
