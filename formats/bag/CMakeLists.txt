strata_library(strata_format_bag SOURCES bag.cc DEPS strata_common)
