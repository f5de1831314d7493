strata_library(strata_loopclose_visual SOURCES visual_loopclose.cc
  DEPS strata_common strata_visual strata_format_features strata_format_posegraph opencv_core
       opencv_calib3d)
strata_test(visual_loopclose_test SOURCES visual_loopclose_test.cc
  DEPS strata_loopclose_visual strata_extract strata_rgbd_testing LABELS realdata e2e)
