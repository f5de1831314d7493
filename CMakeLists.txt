cmake_minimum_required(VERSION 3.25)
# C is enabled on purpose: PCL's VTK dependency needs MPI::MPI_C (see ../shared/NOTES.md).
project(strata VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

option(STRATA_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(STRATA_TSAN "Build with ThreadSanitizer" OFF)
option(STRATA_BUILD_BENCH "Build the benchmarks in bench/" ON)
if(STRATA_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(STRATA_TSAN)
  # -O1 -g1 (after the build type's flags, so they win): TSan's advice, line tables suffice for
  # its reports, and the build takes about half the time of -O2 -g on our 2 cores.
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer -O1 -g1)
  add_link_options(-fsanitize=thread)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

include(cmake/Strata.cmake)
include(cmake/Layers.cmake)

find_package(Threads REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(Ceres REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d)
find_package(OpenEXR REQUIRED)
find_package(PNG REQUIRED)
find_package(octomap REQUIRED)
find_package(MPI COMPONENTS C)
find_package(PCL REQUIRED COMPONENTS common io filters features registration kdtree search segmentation)
find_package(GTest REQUIRED)
if(STRATA_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

configure_file(common/version.h.in ${PROJECT_BINARY_DIR}/generated/common/version.h @ONLY)
include_directories(${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/generated)

enable_testing()
include(GoogleTest)

# Each folder below discovers its own modules (one sub-folder each), so adding a stage or a
# format never edits a shared list. The layers, lowest first (cmake/Layers.cmake checks them).
add_subdirectory(common)
add_subdirectory(types)
add_subdirectory(formats)
add_subdirectory(core)
add_subdirectory(stages)
add_subdirectory(tests)
if(STRATA_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# What `make test-sanitize` builds (all targets of a sanitizer build would cost twice the time):
#  - strata_asan_targets: every test executable labelled unit or format, the fuzz replays and every
#    strata-* tool (the tests run tools; corpus_test runs most of them), i.e. what
#    `ctest -L 'unit|format|fuzz'` needs;
#  - strata_tsan_targets: the stages with --threads (sim extract label loopclose match optimize)
#    and determinism_test, which runs each with 1 and 2 threads.
function(strata_collect_targets dir out)
  get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  foreach(sub IN LISTS subdirs)
    strata_collect_targets(${sub} sub_targets)
    list(APPEND targets ${sub_targets})
  endforeach()
  set(${out} ${targets} PARENT_SCOPE)
endfunction()
strata_collect_targets(${PROJECT_SOURCE_DIR} strata_all_targets)
strata_check_link_layers("${strata_all_targets}")
add_custom_target(strata_asan_targets)
add_dependencies(strata_asan_targets strata_fuzzers)
foreach(target IN LISTS strata_all_targets)
  get_target_property(labels ${target} STRATA_TEST_LABELS)
  if(target MATCHES "^strata-" OR (labels AND labels MATCHES "(^|;)(unit|format)(;|$)"))
    add_dependencies(strata_asan_targets ${target})
  endif()
endforeach()
# Every strata-* tool (no test, no benchmark); `make map` builds those its run calls (MAP_TOOLS in
# pipelines/map.mk).
add_custom_target(strata_tools)
foreach(target IN LISTS strata_all_targets)
  if(target MATCHES "^strata-")
    add_dependencies(strata_tools ${target})
  endif()
endforeach()
add_custom_target(strata_tsan_targets)
add_dependencies(strata_tsan_targets strata-sim strata-extract strata-label strata-loopclose
  strata-match strata-optimize determinism_test)
