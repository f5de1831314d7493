strata_library(strata_label
  SOURCES features.cc detector.cc
  DEPS strata_common strata_format_objectdb strata_visual
       opencv_core opencv_imgproc opencv_imgcodecs opencv_features2d opencv_calib3d)
strata_test(label_detector_test SOURCES detector_test.cc DEPS strata_label LABELS unit realdata)
