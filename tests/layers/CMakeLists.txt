# The include order of the layers (cmake/check_includes.cmake) over the source tree, and the same
# script on a small tree with two violations, which it must name (the output is what passes: a
# formats/ header including core/, a stage including another stage).
add_test(NAME layers
  COMMAND ${CMAKE_COMMAND} -DSTRATA_ROOT=${PROJECT_SOURCE_DIR}
          -P ${PROJECT_SOURCE_DIR}/cmake/check_includes.cmake)
set_tests_properties(layers PROPERTIES LABELS unit)
add_test(NAME layers_refuses_bad_tree
  COMMAND ${CMAKE_COMMAND} -DSTRATA_ROOT=${CMAKE_CURRENT_SOURCE_DIR}/bad_tree
          -P ${PROJECT_SOURCE_DIR}/cmake/check_includes.cmake)
set_tests_properties(layers_refuses_bad_tree PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION
  "another:\n  formats/x/x.h includes core/y/y.h\n  stages/a/a.cc includes stages/b/b.h\nMove the shared")
