# Issue 20: time per spoken destination (recognition + route), strata-route --voice against
# pocketsphinx_continuous on the same WAV as the floor. A harness (plain main): run.sh embeds its
# printed table. Needs espeak-ng and sox (the utterances are made when it runs).
add_executable(voice_bench ${CMAKE_CURRENT_SOURCE_DIR}/voice_bench.cc)
target_link_libraries(voice_bench PRIVATE strata_voice_corpus strata_route)
add_dependencies(voice_bench strata-sim strata-route)
