#pragma once
// The scan-matching view of a log's laser calibration (formats/log): mount, beam angles and
// valid ranges.
#include "core/scan_matching/scan_matching.h"
#include "formats/log/log.h"

namespace strata::scan_matching {

inline ScanGeometry ScanGeometryOf(const log::LaserCalibration& c) {
  ScanGeometry g;
  g.base_from_laser = c.base_from_laser;
  g.angle_min_rad = c.angle_min_rad;
  g.angle_increment_rad = c.angle_increment_rad;
  g.range_min_m = c.range_min_m;
  g.range_max_m = c.range_max_m;
  return g;
}

}  // namespace strata::scan_matching
