strata_library(strata_format_keyframes SOURCES keyframes.cc DEPS strata_common)
strata_test(keyframes_test SOURCES keyframes_test.cc DEPS strata_format_keyframes LABELS format)
