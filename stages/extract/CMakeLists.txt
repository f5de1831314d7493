strata_library(strata_extract
  SOURCES extract.cc
  DEPS strata_common strata_visual strata_format_features strata_format_log opencv_core opencv_imgproc
       opencv_features2d)
strata_tool(extract SOURCES main.cc DEPS strata_extract)
# Test helper shared by the RGB-D stages: builds a strata log from a TUM-style data folder.
strata_library(strata_rgbd_testing SOURCES rgbd_testing.cc
  DEPS strata_format_log strata_format_trajectory strata_testing opencv_imgcodecs)
strata_test(extract_test SOURCES extract_test.cc DEPS strata_extract strata_rgbd_testing
  strata_format_trajectory
  LABELS unit realdata)
