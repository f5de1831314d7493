strata_library(strata_format_log
  SOURCES log.cc
  DEPS strata_common strata_types strata_format_trajectory Eigen3::Eigen nlohmann_json::nlohmann_json
       opencv_core opencv_imgcodecs)
strata_test(log_test SOURCES log_test.cc DEPS strata_format_log LABELS format)
