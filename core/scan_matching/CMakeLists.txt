strata_library(strata_scan_matching
  SOURCES points.cc likelihood_field.cc correlative_search.cc branch_and_bound.cc
          refine.cc global_search.cc consensus.cc
  DEPS strata_common strata_types strata_format_log Eigen3::Eigen Ceres::ceres)
strata_test(scan_matching_test SOURCES scan_matching_test.cc DEPS strata_scan_matching LABELS unit)
