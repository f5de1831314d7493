strata_library(strata_visual
  SOURCES rigid.cc matching.cc vocabulary.cc word_scan.cc plane.cc
  DEPS strata_common strata_geometry Eigen3::Eigen)
# PCL (its VoxelGrid) is confined to icp.cc.
strata_library(strata_visual_icp SOURCES icp.cc DEPS strata_common strata_geometry ${PCL_LIBRARIES})
target_include_directories(strata_visual_icp SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
strata_test(visual_test SOURCES visual_test.cc DEPS strata_visual LABELS unit)
strata_test(icp_test SOURCES icp_test.cc DEPS strata_visual_icp LABELS unit)
