strata_library(strata_geometry SOURCES odometry.cc DEPS strata_types strata_format_log Eigen3::Eigen)
strata_test(geometry_test SOURCES geometry_test.cc DEPS strata_geometry LABELS unit)
