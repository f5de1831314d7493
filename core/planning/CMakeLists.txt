strata_library(strata_planning SOURCES costmap.cc planner.cc DEPS strata_common Eigen3::Eigen)
strata_test(planning_test SOURCES planning_test.cc DEPS strata_planning LABELS unit)
