#pragma once
// 2D laser scan matching shared by strata-match and strata-loopclose:
//  - scan points in the base frame, voxel-filtered;
//  - a likelihood field (Olson 2009): each cell holds exp(-d^2 / (2 sigma^2)) of the distance d
//    to the nearest scan point of a submap, so a scan that fits the submap scores near 1;
//  - a brute-force correlative search over a small window (local matching, odometry-seeded);
//  - a multi-resolution branch-and-bound correlative search (Hess et al. 2016, section V.C, as
//    Cartographer's FastCorrelativeScanMatcher2D) for loop closures over large windows;
//  - a global search of a submap over a whole map and every heading (global_search.h), and the
//    verification of several such matches by agreement on one rigid transform (consensus.h), for
//    strata-align;
//  - a Ceres refinement on the bicubic-interpolated field, whose Gauss-Newton Hessian gives the
//    information matrix of the match and, through its eigenvalues, detects degenerate scans
//    (corridors) where the fit constrains one translation direction poorly.
// This header gathers the parts, one file each: points.h, likelihood_field.h,
// correlative_search.h (brute force), branch_and_bound.h, refine.h (the Ceres fit, its
// information and the degeneracy check). Their data-parallel loops run on a WorkerPool
// (common/parallel.h): each loop is cut into one contiguous chunk per thread and every chunk
// writes only its own outputs, combined afterwards in chunk order, so the results do not depend
// on the thread count.
#include "common/parallel.h"
#include "core/scan_matching/branch_and_bound.h"
#include "core/scan_matching/consensus.h"
#include "core/scan_matching/correlative_search.h"
#include "core/scan_matching/global_search.h"
#include "core/scan_matching/likelihood_field.h"
#include "core/scan_matching/points.h"
#include "core/scan_matching/refine.h"
