strata_library(strata_format_gltf SOURCES gltf.cc
  DEPS strata_common Eigen3::Eigen nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs)
# tinygltf is only the independent reader of the tests (its implementation is compiled once, there).
strata_test(gltf_test SOURCES gltf_test.cc DEPS strata_format_gltf LABELS format)
