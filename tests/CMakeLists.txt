strata_library(strata_testing SOURCES support/testing.cc DEPS GTest::gtest)
# Defaults when STRATA_BIN / STRATA_SOURCE_DIR are not in the environment.
target_compile_definitions(strata_testing PRIVATE
  STRATA_DEFAULT_BIN="${PROJECT_BINARY_DIR}/bin" STRATA_DEFAULT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# End-to-end, golden and fuzz suites live in sub-folders.
strata_add_modules()
