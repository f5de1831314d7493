strata_library(strata_fleet SOURCES fleet.cc process.cc DEPS strata_format_fleet strata_common)
strata_tool(fleet SOURCES main.cc DEPS strata_fleet)
strata_test(fleet_test SOURCES fleet_test.cc DEPS strata_fleet LABELS unit)
