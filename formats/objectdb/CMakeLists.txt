strata_library(strata_format_objectdb SOURCES objectdb.cc DEPS strata_common opencv_core)
strata_test(objectdb_test SOURCES objectdb_test.cc DEPS strata_format_objectdb LABELS format)
