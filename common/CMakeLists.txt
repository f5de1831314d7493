strata_library(strata_common
  SOURCES error.cc file_io.cc binary.cc manifest.cc cli.cc progress.cc parallel.cc
  DEPS nlohmann_json::nlohmann_json OpenSSL::Crypto Threads::Threads)
strata_test(common_test SOURCES common_test.cc DEPS strata_common LABELS unit)
