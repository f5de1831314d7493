# strata-cloudfuse against PCL VoxelGrid + StatisticalOutlierRemoval + NormalEstimationOMP and
# OctoMap insertPointCloud over the same points (STRATA_DATA: the TUM fr3_cabinet keyframes).
strata_bench(cloudfuse_bench SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/cloudfuse_bench.cc
  DEPS strata_cloudfuse strata_extract strata_rgbd_testing strata_testing ${PCL_LIBRARIES}
       ${OCTOMAP_LIBRARIES})
target_include_directories(cloudfuse_bench SYSTEM PRIVATE ${PCL_INCLUDE_DIRS} ${OCTOMAP_INCLUDE_DIRS})
# NormalEstimationOMP is OpenMP in PCL's headers: without the flag it runs on one core.
find_package(OpenMP COMPONENTS CXX)
if(OpenMP_CXX_FOUND)
  target_link_libraries(cloudfuse_bench PRIVATE OpenMP::OpenMP_CXX)
endif()
