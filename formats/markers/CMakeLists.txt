strata_library(strata_format_markers SOURCES markers.cc
  DEPS strata_common Eigen3::Eigen nlohmann_json::nlohmann_json)
strata_test(markers_test SOURCES markers_test.cc DEPS strata_format_markers LABELS format)
