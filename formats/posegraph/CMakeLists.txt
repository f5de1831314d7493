strata_library(strata_format_posegraph
  SOURCES posegraph.cc g2o.cc
  DEPS strata_common strata_types Eigen3::Eigen)
strata_test(posegraph_test SOURCES posegraph_test.cc DEPS strata_format_posegraph LABELS format realdata)
