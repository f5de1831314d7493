# CHOLMOD (SuiteSparse, which Ceres already depends on) for SE-Sync's sparse Cholesky
# factorisations; Spectra (header-only) for the certificate's eigenvalue.
find_path(STRATA_CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(STRATA_CHOLMOD_LIBRARY cholmod REQUIRED)
find_path(STRATA_SPECTRA_INCLUDE_DIR Spectra/SymEigsShiftSolver.h REQUIRED)
strata_library(strata_posegraph_solver
  SOURCES costs.cc chordal.cc solver.cc sesync_problem.cc riemannian.cc certificate.cc sesync.cc
  DEPS strata_format_posegraph strata_common Ceres::ceres Eigen3::Eigen ${STRATA_CHOLMOD_LIBRARY})
target_include_directories(strata_posegraph_solver PRIVATE ${STRATA_CHOLMOD_INCLUDE_DIR}
  ${STRATA_SPECTRA_INCLUDE_DIR})
strata_test(posegraph_solver_test SOURCES posegraph_solver_test.cc DEPS strata_posegraph_solver
  LABELS unit realdata)
strata_test(sesync_test SOURCES sesync_test.cc DEPS strata_posegraph_solver LABELS unit realdata)
