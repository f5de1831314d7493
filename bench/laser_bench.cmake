# The laser stages on the real mit-csail log (STRATA_DATA, imported in memory): match and
# loopclose in scans and keyframes per second, rasterize in rays per second against a single
# plain Bresenham loop over the same beams, and peak memory.
strata_bench(laser_bench SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/laser_bench.cc
  DEPS strata_match strata_loopclose strata_rasterize strata_import strata_testing)
