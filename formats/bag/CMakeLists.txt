find_package(BZip2 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(STRATA_BAG_LIBS REQUIRED IMPORTED_TARGET liblz4 libzstd sqlite3 zlib yaml-cpp)
strata_library(strata_format_bag
  SOURCES bag.cc compression.cc file.cc mcap.cc ros1.cc rosbag2.cc
  DEPS strata_common BZip2::BZip2 PkgConfig::STRATA_BAG_LIBS)
strata_test(bag_test SOURCES bag_test.cc DEPS strata_format_bag LABELS format realdata)
