strata_library(strata_visual
  SOURCES rigid.cc matching.cc vocabulary.cc
  DEPS strata_common Eigen3::Eigen)
strata_test(visual_test SOURCES visual_test.cc DEPS strata_visual LABELS unit)
