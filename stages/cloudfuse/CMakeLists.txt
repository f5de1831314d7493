# PCL is confined to cloud_ops.cc.
strata_library(strata_cloudfuse_ops SOURCES cloud_ops.cc DEPS strata_common Eigen3::Eigen ${PCL_LIBRARIES})
target_include_directories(strata_cloudfuse_ops SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
strata_library(strata_cloudfuse SOURCES cloudfuse.cc options.cc
  DEPS strata_common strata_cloudfuse_ops strata_visual strata_format_cloud strata_format_features
       strata_format_posegraph strata_format_trajectory)
strata_tool(cloudfuse SOURCES main.cc DEPS strata_cloudfuse)
strata_test(cloudfuse_test SOURCES cloudfuse_test.cc
  DEPS strata_cloudfuse strata_match_visual strata_extract strata_rgbd_testing
  LABELS realdata e2e)
