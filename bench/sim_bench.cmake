# strata-sim: laser and RGB-D rendering rates, and the time to write the default two-minute log.
strata_bench(sim_bench SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/sim_bench.cc DEPS strata_sim)
