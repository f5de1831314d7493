# Spoken destinations (issue 20): corpora made at test time with espeak-ng and sox, the
# threshold chooser for the development set, and the test-set acceptance.
strata_library(strata_voice_corpus SOURCES corpus.cc evaluate.cc thresholds.cc
  DEPS strata_route strata_format_markers strata_testing strata_common)
add_executable(voice_choose_thresholds choose_thresholds.cc)
target_link_libraries(voice_choose_thresholds PRIVATE strata_voice_corpus)
strata_test(voice_test SOURCES voice_test.cc
  DEPS strata_voice_corpus strata_route strata_format_grid strata_format_markers
       strata_format_trajectory strata_common
  LABELS e2e TIMEOUT 600)
