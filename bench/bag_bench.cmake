# formats/bag's readers and strata-import bag on the real ROS 1 / rosbag2 / MCAP recordings and on
# 10x recordings (bag_bench_10x.py, tests/bag/repeat_mcap.mjs): messages/s, MB/s and peak RSS
# against the bzip2 / lz4 / zstd / sqlite3 command-line floors and python3-rosbag. Needs
# STRATA_DATA (or ../shared/data).
strata_bench(bag_bench SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/bag_bench.cc DEPS strata_format_bag)
add_dependencies(bag_bench strata-import)
