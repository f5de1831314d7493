strata_library(strata_format_grid SOURCES grid.cc DEPS strata_common Eigen3::Eigen OpenEXR::OpenEXR)
strata_test(grid_test SOURCES grid_test.cc DEPS strata_format_grid LABELS format)
