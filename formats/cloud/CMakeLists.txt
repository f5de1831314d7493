# PCL lives only in pcd.cc and OctoMap only in octomap.cc.
strata_library(strata_format_cloud SOURCES pcd.cc octomap.cc
  DEPS strata_common Eigen3::Eigen ${PCL_LIBRARIES} ${OCTOMAP_LIBRARIES})
target_include_directories(strata_format_cloud SYSTEM PRIVATE ${PCL_INCLUDE_DIRS} ${OCTOMAP_INCLUDE_DIRS})
strata_test(cloud_test SOURCES cloud_test.cc DEPS strata_format_cloud LABELS format realdata)
