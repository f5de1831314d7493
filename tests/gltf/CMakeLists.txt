# The real scene (TUM fr3_cabinet RGB-D keyframes) shared by the validator and viewer tests.
strata_library(strata_gltf_real_scene SOURCES real_scene.cc
  DEPS strata_format_gltf strata_common opencv_core opencv_imgcodecs)
# Khronos' gltf-validator (npm, in viewer/node_modules) on the written scenes.
strata_test(gltf_validator_test SOURCES gltf_validator_test.cc
  DEPS strata_gltf_real_scene LABELS format realdata TIMEOUT 120)
