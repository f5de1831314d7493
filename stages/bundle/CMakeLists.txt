# The viewer page is compiled into strata-bundle (viewer_embed.cc), so viewer/ is added here when
# no one added it yet (tests/viewer/CMakeLists.txt checks the same property).
get_property(viewer_added GLOBAL PROPERTY STRATA_VIEWER_ADDED)
if(NOT viewer_added)
  add_subdirectory(${PROJECT_SOURCE_DIR}/viewer ${PROJECT_BINARY_DIR}/viewer-build)
endif()
if(TARGET strata_viewer)
  set(bundle_viewer_source viewer_embed.cc)
  set_source_files_properties(viewer_embed.cc PROPERTIES
    OBJECT_DEPENDS "${STRATA_VIEWER_OUT}/index.html;${STRATA_VIEWER_OUT}/viewer.css;${STRATA_VIEWER_OUT}/viewer.js"
    COMPILE_DEFINITIONS "STRATA_VIEWER_OUT=\"${STRATA_VIEWER_OUT}\"")
else()
  set(bundle_viewer_source viewer_none.cc)
endif()
strata_library(strata_bundle
  SOURCES bundle.cc layers_view.cc derived.cc report.cc sessions.cc ${bundle_viewer_source}
  DEPS strata_common strata_format_grid strata_format_markers strata_format_trajectory
       strata_format_posegraph strata_format_gltf strata_format_cloud strata_format_changes
       strata_format_log strata_truth
       opencv_imgcodecs opencv_imgproc)
if(TARGET strata_viewer)
  add_dependencies(strata_bundle strata_viewer)
endif()
strata_tool(bundle SOURCES main.cc DEPS strata_bundle)
strata_test(bundle_test SOURCES bundle_test.cc DEPS strata_bundle opencv_imgcodecs LABELS unit)
