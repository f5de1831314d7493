# The viewer page in headless Chromium. The page is built by viewer/CMakeLists.txt, included here
# because viewer/ sits outside the module folders (skipped if the top level already added it).
get_property(viewer_added GLOBAL PROPERTY STRATA_VIEWER_ADDED)
if(NOT viewer_added)
  add_subdirectory(${PROJECT_SOURCE_DIR}/viewer ${PROJECT_BINARY_DIR}/viewer-build)
endif()
strata_test(viewer_test SOURCES viewer_test.cc DEPS strata_gltf_real_scene opencv_core opencv_imgcodecs
  LABELS e2e realdata TIMEOUT 240)
target_compile_definitions(viewer_test PRIVATE STRATA_VIEWER_OUT="${STRATA_VIEWER_OUT}")
if(TARGET strata_viewer)
  add_dependencies(viewer_test strata_viewer)
endif()
