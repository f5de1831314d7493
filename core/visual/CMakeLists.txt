strata_library(strata_visual
  SOURCES rigid.cc matching.cc vocabulary.cc word_scan.cc plane.cc
  DEPS strata_common strata_types Eigen3::Eigen)
# PCL (its VoxelGrid) is confined to icp.cc.
strata_library(strata_visual_icp SOURCES icp.cc DEPS strata_common strata_types ${PCL_LIBRARIES})
target_include_directories(strata_visual_icp SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
# Keyframe pairs (descriptors, RANSAC, ICP): apart, so strata_visual stays free of PCL.
strata_library(strata_visual_pair SOURCES pair.cc
  DEPS strata_visual strata_visual_icp strata_format_features)
strata_test(visual_test SOURCES visual_test.cc DEPS strata_visual LABELS unit)
strata_test(icp_test SOURCES icp_test.cc DEPS strata_visual_icp LABELS unit)
