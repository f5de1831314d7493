# Several sessions of one building in one bundle (issue 17): `make map DATA="A B ..."` and
# `make map DATA=C BASE=bundle` on simulated sessions, the bundles read by sessions_test.
# make_sessions.sh makes the logs once (fixture sessions_logs), then each case's bundles.
set(sessions_root ${CMAKE_CURRENT_BINARY_DIR}/bundles)
set(sessions_script ${CMAKE_CURRENT_SOURCE_DIR}/make_sessions.sh)
add_test(NAME sessions_make_logs
  COMMAND ${sessions_script} ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR} ${sessions_root} logs)
set_tests_properties(sessions_make_logs PROPERTIES
  FIXTURES_SETUP sessions_logs LABELS "e2e;slow" TIMEOUT 1200 COST 900)
foreach(case IN ITEMS ward2 base rgbd apart)
  add_test(NAME sessions_make_${case}
    COMMAND ${sessions_script} ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR} ${sessions_root} ${case})
  set_tests_properties(sessions_make_${case} PROPERTIES FIXTURES_SETUP sessions_${case}
    FIXTURES_REQUIRED sessions_logs LABELS "e2e;slow" TIMEOUT 1800 PROCESSORS 2 COST 600)
endforeach()

strata_test(sessions_test SOURCES sessions_test.cc
  DEPS strata_eval strata_format_grid strata_format_markers strata_format_trajectory strata_common
  LABELS e2e TIMEOUT 600)
target_compile_definitions(sessions_test PRIVATE STRATA_SESSIONS_BUNDLES="${sessions_root}")
# Each discovered test needs the bundles of the case its name says (Sessions.Ward2*,
# Sessions.Base*, Sessions.Rgbd*, Sessions.Apart*).
set(sessions_fixtures_script "${CMAKE_CURRENT_BINARY_DIR}/sessions_test_fixtures.cmake")
file(WRITE "${sessions_fixtures_script}"
  "foreach(test IN LISTS sessions_test_TESTS)\n"
  "  foreach(case ward2 base rgbd apart)\n"
  "    string(SUBSTRING \"\${case}\" 0 1 first)\n"
  "    string(TOUPPER \"\${first}\" first)\n"
  "    string(SUBSTRING \"\${case}\" 1 -1 rest)\n"
  "    if(test MATCHES \"^Sessions[.]\${first}\${rest}\")\n"
  "      set_tests_properties(\"\${test}\" PROPERTIES FIXTURES_REQUIRED sessions_\${case})\n"
  "    endif()\n"
  "  endforeach()\n"
  "endforeach()\n")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${sessions_fixtures_script}")
