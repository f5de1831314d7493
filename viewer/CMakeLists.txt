# The viewer page (index.html, viewer.css, viewer.js with three.js bundled by esbuild) built into
# ${PROJECT_BINARY_DIR}/viewer. Needs node and viewer/node_modules (`make deps` runs npm ci); without
# them the page is not built and the viewer tests say so.
set_property(GLOBAL PROPERTY STRATA_VIEWER_ADDED TRUE)
find_program(STRATA_NODE node)
set(STRATA_VIEWER_OUT ${PROJECT_BINARY_DIR}/viewer CACHE INTERNAL "Folder of the built viewer page")
if(STRATA_NODE AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/node_modules/esbuild/package.json
   AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/node_modules/three/package.json)
  set(outputs ${STRATA_VIEWER_OUT}/index.html ${STRATA_VIEWER_OUT}/viewer.css ${STRATA_VIEWER_OUT}/viewer.js)
  add_custom_command(OUTPUT ${outputs}
    COMMAND ${STRATA_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/build.mjs --out ${STRATA_VIEWER_OUT}
    DEPENDS build.mjs index.html src/main.js src/viewer.css package-lock.json
    COMMENT "Bundling the viewer page (three.js, esbuild)"
    VERBATIM)
  add_custom_target(strata_viewer ALL DEPENDS ${outputs})
else()
  message(STATUS "viewer: node or viewer/node_modules missing (run make deps): page not built")
endif()
