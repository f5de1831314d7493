# End-to-end regression suite: `make map` on the bundled simulated log and on the real logs and
# frames in STRATA_DATA, the bundles' accuracy figures asserted against tests/e2e/thresholds.json,
# their exports opened by the tools their users use, the viewer in headless Chromium and
# strata-route on the ward bundle.
#
# Each bundle is made once per `ctest` run by a fixture (make_map.sh) and read by every test that
# needs it: the ward twice (compared byte for byte: `ward`, make -j2 with every stage at 2 threads,
# which the other tests read; `ward-serial`, make -j1 with every stage at 1), mit-csail and the
# TUM cabinet once each. Nothing else in the suite runs the ward pipeline.
set(e2e_bundles ${CMAKE_CURRENT_BINARY_DIR}/bundles)
set(e2e_script ${CMAKE_CURRENT_SOURCE_DIR}/make_map.sh)
# fixture name, bundle folder, make -j and threads per stage, data under STRATA_DATA (empty: the
# simulated ward)
foreach(spec IN ITEMS "ward|ward|2|" "ward_serial|ward-serial|1|"
                      "mit_csail|mit-csail|2|carmen/mit-csail/mit-csail.clf"
                      "cabinet|cabinet|2|tum_fr3_cabinet_kf")
  string(REPLACE "|" ";" spec "${spec}")
  list(GET spec 0 fixture)
  list(GET spec 1 folder)
  list(GET spec 2 jobs)
  list(GET spec 3 data)
  add_test(NAME e2e_make_map_${fixture}
    COMMAND ${e2e_script} ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR} ${e2e_bundles}/${folder} ${jobs} ${data})
  set_tests_properties(e2e_make_map_${fixture} PROPERTIES
    FIXTURES_SETUP e2e_${fixture} LABELS "e2e;slow" TIMEOUT 1200 PROCESSORS ${jobs} COST 500)
endforeach()
# The ward's bundle heads the suite's longest chain (ward -> changes_make_bundle -> the change
# tests): CTest starts the costliest ready test first (COST, when it has no timings of its own).
set_tests_properties(e2e_make_map_ward PROPERTIES COST 1000)

strata_test(e2e_test SOURCES e2e_test.cc
  DEPS strata_eval strata_route strata_format_grid strata_format_markers strata_format_trajectory
       strata_format_cloud strata_common opencv_core opencv_imgproc opencv_imgcodecs
  LABELS e2e TIMEOUT 600)
target_compile_definitions(e2e_test PRIVATE STRATA_E2E_BUNDLES="${e2e_bundles}"
  STRATA_VIEWER_OUT="${STRATA_VIEWER_OUT}")
# The discovered tests require the fixture of the bundle their name starts with (E2E.Ward*: the
# ward, and the serial one too for the determinism test; E2E.MitCsail*; E2E.Cabinet*). This script runs
# after the discovered tests are defined (as strata_test's labels script does).
set(e2e_fixtures_script "${CMAKE_CURRENT_BINARY_DIR}/e2e_test_fixtures.cmake")
file(WRITE "${e2e_fixtures_script}"
  "foreach(test IN LISTS e2e_test_TESTS)\n"
  "  if(test MATCHES \"^E2E[.]Ward.*Determin\")\n"
  "    set_tests_properties(\"\${test}\" PROPERTIES FIXTURES_REQUIRED \"e2e_ward;e2e_ward_serial\")\n"
  "  elseif(test MATCHES \"^E2E[.]Ward\")\n"
  "    set_tests_properties(\"\${test}\" PROPERTIES FIXTURES_REQUIRED e2e_ward)\n"
  "  elseif(test MATCHES \"^E2E[.]MitCsail\")\n"
  "    set_tests_properties(\"\${test}\" PROPERTIES FIXTURES_REQUIRED e2e_mit_csail)\n"
  "  elseif(test MATCHES \"^E2E[.]Cabinet\")\n"
  "    set_tests_properties(\"\${test}\" PROPERTIES FIXTURES_REQUIRED e2e_cabinet)\n"
  "  endif()\n"
  "endforeach()\n")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${e2e_fixtures_script}")
