#include "stages/eval/eval.h"

namespace strata::eval {

const cli::OptionTable<AteOptions>& AteOptionTable() {
  static const cli::OptionTable<AteOptions> table = {
      {"sim3", "--sim3", &AteOptions::sim3, "Align with a similarity (also estimates the scale)",
       cli::kOnOff},
      {"max_dt", "--max-dt", &AteOptions::max_dt, "Stamp association tolerance, seconds"}};
  return table;
}

const cli::OptionTable<RpeOptions>& RpeOptionTable() {
  static const cli::OptionTable<RpeOptions> table = {
      {"delta", "--delta", &RpeOptions::delta_s, "Time between the poses of a pair, seconds"},
      {"max_dt", "--max-dt", &RpeOptions::max_dt, "Stamp association tolerance, seconds"}};
  return table;
}

const cli::OptionTable<RelationsOptions>& RelationsOptionTable() {
  static const cli::OptionTable<RelationsOptions> table = {
      {"max_dt", "--max-dt", &RelationsOptions::max_dt, "Nearest pose tolerance, seconds"},
      {"stamp_offset", "--stamp-offset", &RelationsOptions::stamp_offset,
       "Added to the trajectory's stamps, seconds"}};
  return table;
}

const cli::OptionTable<GridOptions>& GridOptionTable() {
  static const cli::OptionTable<GridOptions> table = {
      {"tolerance_cells", "--tolerance", &GridOptions::tolerance_cells,
       "Cells around an occupied cell searched for occupied recall/precision"}};
  return table;
}

const cli::OptionTable<CrispnessOptions>& CrispnessOptionTable() {
  static const cli::OptionTable<CrispnessOptions> table = {
      {"max_range_m", "--max-range", &CrispnessOptions::max_range_m,
       "Returns beyond are not scored, metres"}};
  return table;
}

}  // namespace strata::eval
