# The fleet on the local engine and on a real one-node Slurm started by the test itself
# (fleet_slurm_test.sh; `ctest -L slurm` runs it alone).
add_test(NAME fleet_slurm
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fleet_slurm_test.sh ${PROJECT_SOURCE_DIR}
          ${PROJECT_BINARY_DIR}/bin ${CMAKE_CURRENT_BINARY_DIR}/scratch)
set_tests_properties(fleet_slurm PROPERTIES LABELS "slurm;e2e" TIMEOUT 600 SKIP_RETURN_CODE 77
  RUN_SERIAL TRUE)
