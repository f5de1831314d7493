# One file per format: pgm.cc, map_yaml.cc, map.cc (occupancy maps), costmap.cc, exr.cc (OpenEXR
# only there).
strata_library(strata_format_grid SOURCES grid.cc pgm.cc map_yaml.cc map.cc costmap.cc exr.cc
  DEPS strata_common Eigen3::Eigen OpenEXR::OpenEXR)
strata_test(grid_test SOURCES grid_test.cc DEPS strata_format_grid LABELS format)
