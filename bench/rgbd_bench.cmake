# The RGB-D stages on the real TUM fr3_cabinet keyframes (STRATA_DATA): extract in keyframes per
# second against bare OpenCV ORB detect+compute on the same decoded images, visual match
# (RANSAC only and with ICP), loop-closure detection, and the cloudfuse voxel map against PCL
# VoxelGrid on the same points; peak memory of the voxel map against the number of frames.
strata_bench(rgbd_bench SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/rgbd_bench.cc
  DEPS strata_extract strata_match_visual strata_loopclose_visual strata_cloudfuse
       opencv_imgcodecs opencv_features2d)
