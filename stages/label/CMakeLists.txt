strata_library(strata_label
  SOURCES features.cc detector.cc geometry.cc label.cc options.cc
  DEPS strata_common strata_format_objectdb strata_format_log strata_format_trajectory
       strata_format_markers strata_format_grid
       opencv_core opencv_imgproc opencv_imgcodecs opencv_features2d opencv_calib3d)
strata_tool(label SOURCES main.cc DEPS strata_label)
strata_test(label_detector_test SOURCES detector_test.cc DEPS strata_label LABELS unit realdata)
strata_test(label_test SOURCES label_test.cc DEPS strata_label LABELS e2e realdata TIMEOUT 600)
