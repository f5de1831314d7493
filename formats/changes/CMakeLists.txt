strata_library(strata_format_changes SOURCES changes.cc
  DEPS strata_common strata_format_grid Eigen3::Eigen nlohmann_json::nlohmann_json)
strata_test(changes_format_test SOURCES changes_test.cc DEPS strata_format_changes LABELS format)
