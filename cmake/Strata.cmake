# Helpers shared by every module's CMakeLists.txt.

# Adds every direct sub-folder of the current folder that has a CMakeLists.txt, in sorted order.
function(strata_add_modules)
  file(GLOB children LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
  list(SORT children)
  foreach(child IN LISTS children)
    if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${child} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${child}/CMakeLists.txt)
      add_subdirectory(${child})
    endif()
  endforeach()
endfunction()

# strata_library(NAME SOURCES a.cc b.cc DEPS lib1 lib2)
function(strata_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_link_libraries(${name} PUBLIC ${ARG_DEPS})
endfunction()

# strata_tool(STAGE SOURCES main.cc DEPS lib): builds the executable strata-STAGE.
function(strata_tool stage)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(strata-${stage} ${ARG_SOURCES})
  target_link_libraries(strata-${stage} PRIVATE ${ARG_DEPS})
endfunction()

# strata_test(NAME SOURCES x_test.cc DEPS lib LABELS unit format)
# Tests read real data through STRATA_DATA (default ../shared/data beside the checkout) and find
# the tools in STRATA_BIN.
function(strata_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} strata_testing GTest::gtest GTest::gtest_main)
  # Read back by the sanitizer build targets (top-level CMakeLists.txt) and the layering check
  # (cmake/Layers.cmake: a test may link any layer).
  set_property(TARGET ${name} PROPERTY STRATA_TEST_LABELS "${ARG_LABELS}")
  set_property(TARGET ${name} PROPERTY STRATA_TEST ON)
  # CMake 3.25's gtest_discover_tests flattens list-valued PROPERTIES (no escaping survives its
  # cmake_parse_arguments), so a second label or a second ENVIRONMENT entry shifted every later
  # property. Only single-valued properties go through it; the labels are set by a script of our
  # own that CTest includes after the discovered tests (it walks the ${name}_TESTS list), so every
  # label applies. The paths are also compiled into strata_testing (tests/CMakeLists.txt).
  gtest_discover_tests(${name}
    DISCOVERY_MODE PRE_TEST
    PROPERTIES TIMEOUT ${ARG_TIMEOUT}
    ENVIRONMENT "STRATA_BIN=${PROJECT_BINARY_DIR}/bin")
  if(ARG_LABELS)
    # Slow and end-to-end tests start before the quick ones (COST: CTest runs the costliest
    # ready test first when it has no timings of its own, as in CI's fresh build folder), so
    # that a run does not end on one long test while the other core idles.
    set(cost 1)
    if("slow" IN_LIST ARG_LABELS)
      set(cost 100)
    elseif("e2e" IN_LIST ARG_LABELS)
      set(cost 50)
    elseif("realdata" IN_LIST ARG_LABELS)
      set(cost 20)
    endif()
    set(labels_script "${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake")
    file(WRITE "${labels_script}"
      "foreach(test IN LISTS ${name}_TESTS)\n"
      "  set_tests_properties(\"\${test}\" PROPERTIES LABELS \"${ARG_LABELS}\" COST ${cost})\n"
      "endforeach()\n")
    set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${labels_script}")
  endif()
endfunction()
