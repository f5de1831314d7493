#pragma once
// strata-changes GRID... --out DIR: what changed between sessions of one building, from their
// occupancy grids in one map frame (spec of the outputs: formats/changes/README.md).
//
// Each cell of the sessions' common lattice is free (value <= free_max), occupied
// (>= occupied_min) or unknown in each session; unknown is never taken for free. A cell whose
// state flips between two consecutive sessions that observed it is a candidate: appeared (free,
// then occupied) or disappeared (occupied, then free). A candidate counts only when no cell
// within tolerance_m was occupied in the other session of the flip (so that a wall drawn a cell
// further in one session than in the other is not a change). The candidates of one transition
// (kind, from, to) within link_m of each other form a region; regions smaller than min_area_m2
// are dropped as noise.
//
// Output: changes.json (strata.changes v1), changes.pgm, manifest.json (format
// "strata.changes", version 1) last. Deterministic; single-threaded.
#include <filesystem>
#include <string>
#include <vector>

#include "common/options.h"
#include "formats/changes/changes.h"
#include "formats/grid/grid.h"

namespace strata::changes {

struct Options {
  // One occupancy grid per session, earliest first: a nav2 map YAML (grid.yaml) or a folder
  // holding one (strata-rasterize's output). All in one map frame, at one resolution, with
  // origins on one lattice (sides and origins may differ).
  std::vector<std::filesystem::path> grids;
  std::filesystem::path out;     // folder to write; its manifest is written last
  int occupied_min = 65;         // a cell is occupied at this value or above (nav2 map_saver's)
  int free_max = 25;             // free at this value or below; between, and -1: unknown
  double tolerance_m = 0.1;      // a flip counts only this far from the other session's obstacles
  double register_m = 0.15;      // tile-by-tile shift of a later grid onto an earlier one, at most
  double register_tile_m = 2.0;  // side of the registration tiles
  double link_m = 0.1;           // changed cells this close (Chebyshev) join one region (>= 1 cell)
  double min_area_m2 = 0.05;     // smaller regions are noise
};

// Every option with its flag, help and manifest key (main.cc's flags, the manifest's options).
const cli::OptionTable<Options>& OptionTable();

struct Comparison {
  ChangeSet set;                  // geometry, sessions' geometry and counts, regions
  std::vector<uint8_t> compared;  // per cell of set.geometry: observed in >= 2 sessions
};

// Compares the sessions' grids (`names` for error messages). Throws Error on grids that do not
// share a resolution and a lattice, UsageError on thresholds out of range.
Comparison Compare(const std::vector<grid::OccupancyGrid>& grids,
                   const std::vector<std::filesystem::path>& names, const Options& options);

// Reads the grids, compares them and writes changes.json, changes.pgm and manifest.json.
ChangeSet Run(const Options& options);

}  // namespace strata::changes
