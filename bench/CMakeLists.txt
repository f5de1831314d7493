# Benchmarks print figures; they never assert timings. `make bench` runs them all.
# strata_bench(NAME SOURCES x_bench.cc DEPS lib): a Google Benchmark executable.
function(strata_bench name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} benchmark::benchmark)
endfunction()
file(GLOB bench_sources ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cmake)
list(SORT bench_sources)
foreach(f IN LISTS bench_sources)
  include(${f})
endforeach()
