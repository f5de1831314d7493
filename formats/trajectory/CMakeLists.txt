strata_library(strata_format_trajectory SOURCES tum.cc DEPS strata_common Eigen3::Eigen)
strata_test(trajectory_test SOURCES trajectory_test.cc DEPS strata_format_trajectory LABELS format realdata)
