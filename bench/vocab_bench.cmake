# Issue 10, visual loop closure against the length of the log: simulated ward logs of growing
# duration, DetectLoops with the exact word scan and with the vocabulary tree, the CPU of each
# part, the curve and its exponent. A harness (plain main), as scale_bench.
add_executable(vocab_bench ${CMAKE_CURRENT_SOURCE_DIR}/vocab_bench.cc)
target_link_libraries(vocab_bench PRIVATE strata_loopclose_visual)
add_dependencies(vocab_bench strata-sim strata-extract)
