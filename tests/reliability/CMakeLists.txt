# Faults (kill, full disk, unwritable output) and --threads determinism of the stages.
strata_library(strata_reliability_util SOURCES reliability_util.cc DEPS strata_common strata_testing)
strata_test(faults_test SOURCES faults_test.cc DEPS strata_reliability_util strata_format_log
  strata_format_trajectory LABELS e2e TIMEOUT 300)
strata_test(determinism_test SOURCES determinism_test.cc DEPS strata_reliability_util
  LABELS e2e TIMEOUT 600)
strata_test(false_loops_sim_test SOURCES false_loops_sim_test.cc DEPS strata_eval
  strata_format_log strata_format_posegraph strata_format_trajectory strata_testing
  LABELS e2e TIMEOUT 600)
