#pragma once
// Scoring a raw log's trajectory against a corrected CARMEN log of the same recording.
//
// A corrected log (e.g. the GMapping-corrected CSAIL log) keeps some of the raw log's scans, each
// with its range array unchanged, and its stamps are printed with %g (1.13486e+09: useless to
// match). So each corrected scan is matched to the raw scan with the identical ranges (taken in
// order: the corrected scans are a subsequence of the raw ones), and the corrected pose at that
// scan becomes the reference for the raw trajectory at the raw scan's stamp.
#include <cstddef>
#include <optional>
#include <vector>

#include "formats/log/log.h"
#include "formats/trajectory/tum.h"
#include "stages/eval/eval.h"

namespace strata::eval {

struct ScanCorrespondence {
  size_t corrected_scans = 0;  // scans in the corrected log
  size_t matched = 0;          // of those, matched to a raw scan with identical ranges
  size_t repeated = 0;         // corrected scans whose ranges occur more than once in the raw log
  std::vector<size_t> raw_index;        // per matched corrected scan (in order), its raw scan
  std::vector<size_t> corrected_index;  // the corrected scan of each match
};
// The raw scan of each corrected scan: the first raw scan after the previous match whose range
// array equals it bit for bit (a corrected scan with no such raw scan is left out).
ScanCorrespondence MatchScansByRanges(const std::vector<log::LaserScan>& raw,
                                      const std::vector<log::LaserScan>& corrected);

struct CorrectedScore {
  ScanCorrespondence correspondence;
  size_t scored = 0;                 // matched scans within the trajectory's stamps
  AteResult ate;                     // SE(3) Umeyama alignment of ours onto the corrected poses
  trajectory::Trajectory reference;  // the corrected poses at the raw stamps of their scans
  std::optional<GridAgreement> grid;
};
// Scores `trajectory` (the raw log's stamps) against the corrected log's ground truth (its
// groundtruth.tum, one pose per corrected scan). With both grids, also their agreement after the
// ATE alignment (`grid` ours, `reference_grid` rasterised from the corrected log). Throws Error
// when fewer than 3 scans match.
CorrectedScore ScoreAgainstCorrected(const trajectory::Trajectory& trajectory,
                                     const log::LogReader& raw, const log::LogReader& corrected,
                                     const grid::OccupancyGrid* grid = nullptr,
                                     const grid::OccupancyGrid* reference_grid = nullptr);

Json ToJson(const CorrectedScore& r);

}  // namespace strata::eval
