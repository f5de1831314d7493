# The vocabulary types every layer above shares (SE(2) poses, the cross-product matrix, binary
# descriptors): header-only, below formats/ so that formats and core both stand on them.
add_library(strata_types INTERFACE)
target_link_libraries(strata_types INTERFACE Eigen3::Eigen)
strata_test(types_test SOURCES types_test.cc DEPS strata_types LABELS unit)
