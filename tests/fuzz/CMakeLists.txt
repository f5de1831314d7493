# One fuzz target per reader of untrusted input (see README.md). Each is built two ways:
#  - always, with the normal compiler, as fuzz_<target>_replay: the target's seeds and every file
#    of corpus/<target>/ are replayed; a CTest test with label `fuzz`;
#  - with -DSTRATA_FUZZ=ON (clang-14; `make fuzz` configures build-fuzz with
#    -fsanitize=fuzzer-no-link,address,undefined everywhere) also as the libFuzzer executable
#    fuzz_<target>.
option(STRATA_FUZZ "Also build the libFuzzer executables (clang only)" OFF)

strata_library(strata_fuzz_support SOURCES fuzz_support.cc DEPS strata_common)
# The replay main, compiled once (a static library's main is linked in as the executable needs it).
strata_library(strata_fuzz_replay_main SOURCES replay_main.cc DEPS strata_fuzz_support)

# strata_fuzz_target(NAME DEPS lib...)
function(strata_fuzz_target name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  add_executable(fuzz_${name}_replay ${name}_fuzz.cc)
  target_link_libraries(fuzz_${name}_replay PRIVATE strata_fuzz_replay_main strata_fuzz_support
    ${ARG_DEPS})
  target_compile_definitions(fuzz_${name}_replay PRIVATE
    STRATA_FUZZ_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_test(NAME fuzz_${name}_replay
    COMMAND fuzz_${name}_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set_tests_properties(fuzz_${name}_replay PROPERTIES LABELS fuzz TIMEOUT 120)
  if(STRATA_FUZZ)
    add_executable(fuzz_${name} ${name}_fuzz.cc)
    target_link_libraries(fuzz_${name} PRIVATE strata_fuzz_support ${ARG_DEPS})
    target_compile_definitions(fuzz_${name} PRIVATE STRATA_FUZZ_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    add_dependencies(strata_fuzzers fuzz_${name})
  endif()
  add_dependencies(strata_fuzzers fuzz_${name}_replay)
endfunction()

add_custom_target(strata_fuzzers)
strata_fuzz_target(log DEPS strata_format_log)
strata_fuzz_target(posegraph DEPS strata_format_posegraph)
strata_fuzz_target(trajectory DEPS strata_format_trajectory)
strata_fuzz_target(keyframes DEPS strata_format_keyframes)
strata_fuzz_target(grid DEPS strata_format_grid)
strata_fuzz_target(markers DEPS strata_format_markers)
strata_fuzz_target(wav DEPS strata_route)
strata_fuzz_target(features DEPS strata_format_features)
strata_fuzz_target(objectdb DEPS strata_format_objectdb)
strata_fuzz_target(manifest DEPS strata_common)
strata_fuzz_target(world DEPS strata_sim)
strata_fuzz_target(sim_moves DEPS strata_sim)
strata_fuzz_target(changes DEPS strata_format_changes)
strata_fuzz_target(bundle DEPS strata_bundle)
strata_fuzz_target(bundle_align DEPS strata_bundle)
strata_fuzz_target(pcd DEPS strata_format_cloud)
strata_fuzz_target(fleet DEPS strata_format_fleet)
strata_fuzz_target(bag_ros1 DEPS strata_format_bag)
strata_fuzz_target(bag_rosbag2 DEPS strata_format_bag)
strata_fuzz_target(bag_mcap DEPS strata_format_bag)
# One per message decoder of formats/rosmsg (rosmsg_fuzz.h).
foreach(message laserscan odometry tf image compressedimage camerainfo)
  strata_fuzz_target(rosmsg_${message} DEPS strata_format_rosmsg)
endforeach()
