strata_library(strata_rasterize SOURCES rasterize.cc
  DEPS strata_common strata_geometry strata_format_grid strata_format_log strata_format_posegraph
       strata_format_trajectory strata_planning opencv_core opencv_imgcodecs)
strata_tool(rasterize SOURCES main.cc DEPS strata_rasterize)
strata_test(rasterize_test SOURCES rasterize_test.cc DEPS strata_rasterize strata_eval LABELS unit e2e)
strata_test(laser_pipeline_test SOURCES laser_pipeline_test.cc
  DEPS strata_rasterize strata_eval strata_format_trajectory LABELS realdata e2e TIMEOUT 600)
add_dependencies(laser_pipeline_test strata-import strata-match strata-loopclose strata-optimize
                 strata-rasterize)
