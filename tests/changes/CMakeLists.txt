# The change layer on the simulated ward (issue 17, acceptance 6): the e2e suite's ward bundle
# (tests/e2e, fixture e2e_ward_j1: `make map`, seed 1) is the first session; the test simulates
# the second (seed 2, examples/moves/ward_rearranged.json), runs the same full pipeline on it up
# to rasterize, and compares the two grids with strata-changes.
strata_test(changes_ward_test SOURCES changes_ward_test.cc
  DEPS strata_format_changes strata_format_grid strata_common
  LABELS e2e slow TIMEOUT 1500)
target_compile_definitions(changes_ward_test PRIVATE
  STRATA_WARD_BUNDLE="${PROJECT_BINARY_DIR}/tests/e2e/bundles/ward-j1")
set(changes_fixtures_script "${CMAKE_CURRENT_BINARY_DIR}/changes_ward_test_fixtures.cmake")
file(WRITE "${changes_fixtures_script}"
  "foreach(test IN LISTS changes_ward_test_TESTS)\n"
  "  set_tests_properties(\"\${test}\" PROPERTIES FIXTURES_REQUIRED e2e_ward_j1 PROCESSORS 2)\n"
  "endforeach()\n")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${changes_fixtures_script}")
