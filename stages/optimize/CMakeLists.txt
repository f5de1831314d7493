strata_library(strata_optimize
  SOURCES optimize.cc
  DEPS strata_posegraph_solver strata_format_posegraph strata_format_trajectory strata_common)
strata_tool(optimize SOURCES main.cc DEPS strata_optimize)
strata_test(optimize_test SOURCES optimize_test.cc DEPS strata_optimize LABELS e2e realdata)
strata_test(optimize_benchmarks_test SOURCES optimize_benchmarks_test.cc DEPS strata_optimize
  TIMEOUT 600 LABELS realdata slow)
strata_test(false_loops_test SOURCES false_loops_test.cc DEPS strata_posegraph_solver
  TIMEOUT 600 LABELS realdata slow)
strata_test(pipeline_certificate_test SOURCES pipeline_certificate_test.cc DEPS strata_common
  TIMEOUT 600 LABELS e2e realdata slow)
