#include "stages/eval/corrected.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include "common/error.h"
#include "core/truth/truth.h"

namespace strata::eval {

namespace {

bool SameRanges(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

// The corrected log's ground-truth pose of each of its scans (same stamps, as the importer
// writes them); empty where a scan has none.
std::vector<std::optional<Eigen::Isometry3d>> TruthPerScan(const std::vector<log::LaserScan>& scans,
                                                           const trajectory::Trajectory& truth) {
  std::vector<std::optional<Eigen::Isometry3d>> out(scans.size());
  size_t t = 0;
  for (size_t i = 0; i < scans.size(); ++i) {
    while (t < truth.size() && truth[t].stamp < scans[i].stamp) ++t;
    if (t < truth.size() && truth[t].stamp == scans[i].stamp) out[i] = truth[t].pose;
  }
  return out;
}

}  // namespace

ScanCorrespondence MatchScansByRanges(const std::vector<log::LaserScan>& raw,
                                      const std::vector<log::LaserScan>& corrected) {
  ScanCorrespondence r;
  r.corrected_scans = corrected.size();
  size_t next = 0;  // raw scans before this one are taken
  for (size_t c = 0; c < corrected.size(); ++c) {
    size_t found = raw.size();
    for (size_t i = next; i < raw.size(); ++i) {
      if (SameRanges(raw[i].ranges, corrected[c].ranges)) {
        found = i;
        break;
      }
    }
    if (found == raw.size()) continue;
    size_t occurrences = 0;
    for (const log::LaserScan& s : raw) occurrences += SameRanges(s.ranges, corrected[c].ranges);
    if (occurrences > 1) ++r.repeated;
    r.raw_index.push_back(found);
    r.corrected_index.push_back(c);
    ++r.matched;
    next = found + 1;
  }
  return r;
}

CorrectedScore ScoreAgainstCorrected(const trajectory::Trajectory& trajectory,
                                     const log::LogReader& raw, const log::LogReader& corrected,
                                     const grid::OccupancyGrid* grid,
                                     const grid::OccupancyGrid* reference_grid) {
  if (!corrected.info().has_ground_truth) {
    throw ErrorInFile(corrected.manifest_path(),
                      "the corrected log has no ground truth (import it from the corrected "
                      "CARMEN file)");
  }
  const std::vector<log::LaserScan> raw_scans = raw.ReadScans();
  const std::vector<log::LaserScan> corrected_scans = corrected.ReadScans();
  CorrectedScore r;
  r.correspondence = MatchScansByRanges(raw_scans, corrected_scans);
  const auto truth = TruthPerScan(corrected_scans, corrected.ReadGroundTruth());
  // Both trajectories on the raw log's stamps, so ATE's association pairs them exactly.
  trajectory::Trajectory ours;
  trajectory::Trajectory& reference = r.reference;
  for (size_t k = 0; k < r.correspondence.matched; ++k) {
    const double stamp = raw_scans[r.correspondence.raw_index[k]].stamp;
    const auto& ref = truth[r.correspondence.corrected_index[k]];
    if (!ref) continue;
    const std::optional<Eigen::Isometry3d> est = truth::PoseAt(trajectory, stamp);
    if (!est) continue;
    ours.push_back({stamp, *est});
    reference.push_back({stamp, *ref});
  }
  r.scored = ours.size();
  if (r.scored < 3) {
    throw Error("corrected-log score: only " + std::to_string(r.scored) + " of " +
                std::to_string(corrected_scans.size()) + " corrected scans (" +
                corrected.dir().string() + ") match a raw scan of " + raw.dir().string() +
                " within the trajectory (need 3)");
  }
  r.ate = ComputeAte(ours, reference, {.sim3 = false, .max_dt = 0.0});
  if (grid != nullptr && reference_grid != nullptr) {
    // The planar part of the alignment, reversed: ours_from_reference.
    const Eigen::Matrix3d rot = r.ate.reference_from_estimate.linear();
    Eigen::Isometry2d ref_from_ours = Eigen::Isometry2d::Identity();
    ref_from_ours.linear() =
        Eigen::Rotation2Dd(std::atan2(rot(1, 0), rot(0, 0))).toRotationMatrix();
    ref_from_ours.translation() = r.ate.reference_from_estimate.translation().head<2>();
    r.grid = CompareGrids(*grid, *reference_grid, 1, ref_from_ours.inverse());
  }
  return r;
}

Json ToJson(const CorrectedScore& r) {
  Json j = {{"corrected_scans", r.correspondence.corrected_scans},
            {"matched_by_ranges", r.correspondence.matched},
            {"ranges_repeated_in_raw_log", r.correspondence.repeated},
            {"scored", r.scored},
            {"ate", ToJson(r.ate)}};
  if (r.grid) j["grid"] = ToJson(*r.grid);
  return j;
}

}  // namespace strata::eval
