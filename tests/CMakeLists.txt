strata_library(strata_testing SOURCES support/testing.cc DEPS GTest::gtest)
# End-to-end, golden and fuzz suites live in sub-folders.
strata_add_modules()
