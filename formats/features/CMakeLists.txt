strata_library(strata_format_features SOURCES features.cc DEPS strata_common strata_types Eigen3::Eigen nlohmann_json::nlohmann_json
  OpenSSL::Crypto)
strata_test(features_test SOURCES features_test.cc DEPS strata_format_features LABELS format)
