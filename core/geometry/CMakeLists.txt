add_library(strata_geometry INTERFACE)
target_link_libraries(strata_geometry INTERFACE Eigen3::Eigen)
strata_test(geometry_test SOURCES geometry_test.cc DEPS strata_geometry LABELS unit)
