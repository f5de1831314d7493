strata_library(strata_sim
  SOURCES world.cc texture.cc scene.cc motion.cc sensors.cc truth.cc png.cc sim.cc options.cc
  DEPS strata_common strata_geometry strata_format_log strata_format_grid strata_format_markers
       strata_format_trajectory Eigen3::Eigen nlohmann_json::nlohmann_json
       opencv_core opencv_imgproc opencv_imgcodecs PNG::PNG deflate Threads::Threads)
strata_tool(sim SOURCES main.cc DEPS strata_sim)
strata_test(sim_test SOURCES sim_test.cc DEPS strata_sim LABELS unit TIMEOUT 120)
