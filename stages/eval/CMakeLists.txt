strata_library(strata_eval
  SOURCES eval.cc corrected.cc crispness.cc options.cc
  DEPS strata_posegraph_solver strata_format_posegraph strata_format_trajectory strata_format_grid
    strata_format_markers strata_format_log strata_truth strata_common Eigen3::Eigen opencv_imgproc)
strata_tool(eval SOURCES main.cc DEPS strata_eval)
strata_test(eval_test SOURCES eval_test.cc DEPS strata_eval LABELS e2e realdata)
add_dependencies(eval_test strata-import)
strata_test(crispness_test SOURCES crispness_test.cc DEPS strata_eval LABELS unit)
