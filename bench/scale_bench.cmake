# Issue 10 scaling: simulated ward logs of 2, 10 and 60 minutes through the laser tools (wall,
# CPU, peak RSS per stage, the growth exponent), and the stages with --threads at 1 and 2 threads
# with byte-identical outputs. A harness (plain main): run.sh embeds its printed table.
add_executable(scale_bench ${CMAKE_CURRENT_SOURCE_DIR}/scale_bench.cc)
target_link_libraries(scale_bench PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(scale_bench strata-sim strata-match strata-loopclose strata-optimize
                 strata-rasterize)
