# Real ROS bags through strata-import bag and make map (issue 16). The fixtures are written at
# test time by independent tools: python3-rosbag and sqlite3 (write_bad_bags.py), npm @mcap/core
# and @foxglove/rosmsg2-serialization (package.json here, installed by tools/install-deps.sh).
strata_test(bag_import_test SOURCES bag_import_test.cc
  DEPS strata_format_bag strata_format_rosmsg strata_format_log strata_common opencv_core
  LABELS e2e realdata)
add_dependencies(bag_import_test strata-import strata-sim)
strata_test(bag_map_test SOURCES bag_map_test.cc DEPS strata_common LABELS e2e realdata slow
  TIMEOUT 900)
add_dependencies(bag_map_test strata-import strata-sim strata-match strata-loopclose
  strata-optimize strata-rasterize strata-bundle strata-eval strata-extract strata-cloudfuse
  strata-merge strata-label)
