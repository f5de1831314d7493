# PocketSphinx through pkg-config. Debian 12's sphinxbase.pc names /usr/include/sphinxbase, which
# the package does not ship (its headers are under the multiarch folder), so the include list is
# filtered to folders that exist rather than using an IMPORTED_TARGET.
find_package(PkgConfig REQUIRED)
pkg_check_modules(POCKETSPHINX REQUIRED pocketsphinx sphinxbase)
set(route_speech_includes "")
foreach(dir IN LISTS POCKETSPHINX_INCLUDE_DIRS)
  if(IS_DIRECTORY "${dir}")
    list(APPEND route_speech_includes "${dir}")
  endif()
endforeach()
add_library(strata_route_speech INTERFACE)
target_include_directories(strata_route_speech SYSTEM INTERFACE ${route_speech_includes})
target_link_libraries(strata_route_speech INTERFACE ${POCKETSPHINX_LINK_LIBRARIES})

strata_library(strata_route
  SOURCES destination.cc wav.cc voice.cc confirm.cc cloud_points.cc route.cc route_scene.cc
  DEPS strata_common strata_planning strata_route_speech strata_format_grid strata_format_markers
       strata_format_trajectory strata_format_gltf ${PCL_LIBRARIES} opencv_core opencv_imgproc
       opencv_imgcodecs)
target_include_directories(strata_route SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
strata_tool(route SOURCES main.cc DEPS strata_route)
strata_test(route_destination_test SOURCES destination_test.cc DEPS strata_route LABELS unit)
strata_test(route_test SOURCES route_test.cc DEPS strata_route LABELS unit e2e)
strata_test(route_sim_test SOURCES route_sim_test.cc DEPS strata_route LABELS e2e)
