strata_library(strata_bundle
  SOURCES bundle.cc layers_view.cc derived.cc report.cc
  DEPS strata_common strata_format_grid strata_format_markers strata_format_trajectory
       strata_format_posegraph strata_format_gltf strata_format_cloud opencv_imgcodecs opencv_imgproc)
strata_tool(bundle SOURCES main.cc DEPS strata_bundle)
strata_test(bundle_test SOURCES bundle_test.cc DEPS strata_bundle LABELS unit)
