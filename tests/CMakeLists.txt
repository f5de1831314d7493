strata_library(strata_testing SOURCES support/testing.cc DEPS GTest::gtest)
# Defaults when STRATA_BIN / STRATA_SOURCE_DIR are not in the environment.
target_compile_definitions(strata_testing PRIVATE
  STRATA_DEFAULT_BIN="${PROJECT_BINARY_DIR}/bin" STRATA_DEFAULT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Test helper shared by the RGB-D stages' tests: builds a strata log from a TUM-style data folder.
strata_library(strata_rgbd_testing SOURCES support/rgbd_testing.cc
  DEPS strata_format_log strata_format_trajectory strata_testing opencv_imgcodecs)
# End-to-end, golden and fuzz suites live in sub-folders.
strata_add_modules()
