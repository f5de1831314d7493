# strata-label's detector: keyframes per second against the number of objects in the database
# (real Kinect frames of TUM fr2_desk, real and simulated reference objects), at the keyframe's
# size and upsampled twice. Needs STRATA_DATA (or ../shared/data beside the checkout).
strata_bench(label_bench SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/label_bench.cc
  DEPS strata_label strata_testing)
