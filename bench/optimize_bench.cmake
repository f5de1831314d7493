# strata-optimize's solve on the SE-Sync benchmark graphs against a plain Ceres set-up (issue 10):
# wall and CPU time per graph and objective, final costs, speed-up ratio. Needs STRATA_DATA (or
# ../shared/data beside the checkout).
strata_bench(optimize_bench SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/optimize_bench.cc
  DEPS strata_posegraph_solver strata_format_posegraph strata_testing Ceres::ceres)
