strata_library(strata_format_fleet SOURCES fleet.cc DEPS strata_common)
strata_test(fleet_format_test SOURCES fleet_test.cc DEPS strata_format_fleet LABELS format unit)
