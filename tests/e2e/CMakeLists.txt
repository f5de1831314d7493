# End-to-end regression suite: the whole pipeline on the bundled simulated log and on the real
# logs in STRATA_DATA, its accuracy figures asserted against tests/e2e/thresholds.json.
strata_test(e2e_test SOURCES e2e_test.cc
  DEPS strata_eval strata_format_grid strata_format_markers strata_format_trajectory strata_common
  LABELS e2e TIMEOUT 1200)
