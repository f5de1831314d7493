strata_library(strata_extract
  SOURCES extract.cc
  DEPS strata_common strata_visual strata_format_features strata_format_log opencv_core opencv_imgproc
       opencv_features2d)
strata_tool(extract SOURCES main.cc DEPS strata_extract)
strata_test(extract_test SOURCES extract_test.cc DEPS strata_extract strata_rgbd_testing
  strata_format_trajectory
  LABELS unit realdata)
