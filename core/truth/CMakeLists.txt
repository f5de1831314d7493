strata_library(strata_truth SOURCES truth.cc trajectory_error.cc
  DEPS strata_common strata_types strata_format_trajectory Eigen3::Eigen)
strata_test(truth_test SOURCES truth_test.cc DEPS strata_truth LABELS unit)
