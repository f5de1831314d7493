find_package(ZLIB REQUIRED)
strata_library(strata_import
  SOURCES import.cc carmen.cc rgbd.cc graph.cc bag.cc tf_tree.cc cut.cc spill.cc options.cc
  DEPS strata_common strata_geometry strata_format_log strata_format_trajectory strata_format_posegraph strata_format_bag
       strata_format_rosmsg ZLIB::ZLIB
       opencv_core opencv_imgcodecs)
strata_tool(import SOURCES main.cc DEPS strata_import)
strata_test(import_test SOURCES import_test.cc DEPS strata_import LABELS e2e realdata)
add_dependencies(import_test strata-import)
strata_test(tf_tree_test SOURCES tf_tree_test.cc DEPS strata_import LABELS unit)
strata_test(spill_test SOURCES spill_test.cc DEPS strata_import LABELS unit)
