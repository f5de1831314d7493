find_package(OpenSSL REQUIRED)
strata_library(strata_format_rosmsg
  SOURCES definition.cc builtin.cc decode.cc messages.cc
  DEPS strata_common Eigen3::Eigen OpenSSL::Crypto opencv_core opencv_imgproc opencv_imgcodecs)
strata_test(rosmsg_test SOURCES rosmsg_test.cc DEPS strata_format_rosmsg LABELS format realdata)
