strata_library(strata_posegraph_solver
  SOURCES costs.cc chordal.cc solver.cc
  DEPS strata_format_posegraph strata_common Ceres::ceres Eigen3::Eigen)
strata_test(posegraph_solver_test SOURCES posegraph_solver_test.cc DEPS strata_posegraph_solver
  LABELS unit realdata)
