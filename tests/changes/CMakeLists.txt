# The change layer on the simulated ward (issue 17, acceptance 6). The e2e suite's ward bundle
# (tests/e2e, fixture e2e_ward: `make map`, seed 1) is the first session; make_changes.sh
# simulates the second (seed 2, examples/moves/ward_rearranged.json) and adds it with
# `make map BASE=` (fixture changes_bundle); changes_ward_test reads what it made.
set(changes_root ${CMAKE_CURRENT_BINARY_DIR}/ward)
set(changes_ward_bundle ${PROJECT_BINARY_DIR}/tests/e2e/bundles/ward)
add_test(NAME changes_make_bundle
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/make_changes.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}
          ${changes_root} ${changes_ward_bundle})
set_tests_properties(changes_make_bundle PROPERTIES FIXTURES_SETUP changes_bundle
  FIXTURES_REQUIRED e2e_ward LABELS "e2e;slow" TIMEOUT 2400 PROCESSORS 2 COST 800)
strata_test(changes_ward_test SOURCES changes_ward_test.cc
  DEPS strata_format_changes strata_format_grid strata_common
  LABELS e2e slow TIMEOUT 600)
target_compile_definitions(changes_ward_test PRIVATE
  STRATA_WARD_BUNDLE="${changes_ward_bundle}" STRATA_CHANGES_ROOT="${changes_root}")
set(changes_fixtures_script "${CMAKE_CURRENT_BINARY_DIR}/changes_ward_test_fixtures.cmake")
file(WRITE "${changes_fixtures_script}"
  "foreach(test IN LISTS changes_ward_test_TESTS)\n"
  "  set_tests_properties(\"\${test}\" PROPERTIES FIXTURES_REQUIRED \"e2e_ward;changes_bundle\")\n"
  "endforeach()\n")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${changes_fixtures_script}")
