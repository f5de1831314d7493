#pragma once
// What changed between sessions of one building (spec: formats/changes/README.md):
// `changes.json` (format "strata.changes", version 1) lists the regions of cells occupied in one
// session and free in a later one (disappeared) or free and then occupied (appeared), on the
// sessions' common grid lattice; `changes.pgm` shows every cell's outcome as a picture.
//
//   {"format": "strata.changes", "version": 1, "frame": "map",
//    "grid": {"resolution_m": 0.05, "origin_m": [x, y], "width": W, "height": H},
//    "image": "changes.pgm", "sessions": [...], "thresholds": {...}, "cells": {...},
//    "regions": [{"id": 1, "kind": "disappeared", "from_session": 0, "to_session": 1,
//                 "cells": 96, "area_m2": 0.24, "bbox_m": [x0, y0, x1, y1],
//                 "centroid_m": [x, y], "runs": [[row, first, end], ...]}]}
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "common/manifest.h"
#include "formats/grid/grid.h"

namespace strata::changes {

inline constexpr const char* kFormat = "strata.changes";
inline constexpr int kVersion = 1;
// The first comment of changes.pgm.
inline constexpr const char* kImageComment = "strata.changes 1";

// Pixels of changes.pgm (top row = highest y, as grid.pgm). Appeared black and disappeared mid
// grey, so that both stand out of the grid's free white and unknown grey.
inline constexpr uint8_t kPixelAppeared = 0;
inline constexpr uint8_t kPixelDisappeared = 128;
inline constexpr uint8_t kPixelUnchanged = 254;    // observed in two sessions, no change reported
inline constexpr uint8_t kPixelNotCompared = 205;  // observed (free or occupied) in < 2 sessions

enum class Kind {
  kAppeared,     // free in from_session, occupied in to_session (something was put there)
  kDisappeared,  // occupied in from_session, free in to_session (something was taken away)
};
const char* KindName(Kind kind);  // "appeared", "disappeared"

// Cells [x_begin, x_end) of row y (row 0 = lowest y).
struct CellRun {
  int y = 0;
  int x_begin = 0;
  int x_end = 0;
  bool operator==(const CellRun&) const = default;
};

struct Region {
  Kind kind = Kind::kAppeared;
  int from_session = 0;       // the earlier observation of the cells
  int to_session = 1;         // the later one, which differs
  std::vector<CellRun> runs;  // row-major order, disjoint, not touching within a row
  // Derived from the runs and the grid geometry (Derive): what the file states and the reader
  // checks.
  int64_t cells = 0;
  double area_m2 = 0;
  Eigen::Vector2d bbox_min_m = Eigen::Vector2d::Zero();  // outer corners of the cells
  Eigen::Vector2d bbox_max_m = Eigen::Vector2d::Zero();
  Eigen::Vector2d centroid_m = Eigen::Vector2d::Zero();  // mean of the cell centres
};

// One session's grid as the comparison saw it.
struct Session {
  std::string grid_sha256;      // SHA-256 of its grid image (grid.pgm)
  grid::GridGeometry geometry;  // its own grid (a part of the common lattice)
  int64_t free_cells = 0;       // cells it observed free (<= free_max)
  int64_t occupied_cells = 0;   // cells it observed occupied (>= occupied_min)
};

// Cell counts of the comparison (how much the thresholds kept out).
struct CellCounts {
  int64_t compared = 0;          // cells observed (free or occupied) in at least two sessions
  int64_t flipped = 0;           // cells whose state flipped between two consecutive observations
  int64_t beyond_tolerance = 0;  // of those, flips away from the other session's obstacles
  int64_t in_regions = 0;        // of those, in regions of at least the minimum area
};

struct ChangeSet {
  std::string frame = "map";
  grid::GridGeometry geometry;  // the common lattice: every session's grid lies on it
  std::vector<Session> sessions;
  Json thresholds = Json::object();  // the thresholds used (the stage's options)
  CellCounts counts;
  // Ordered by to_session, from_session, kind (appeared first), then first run; ids are 1 + the
  // index.
  std::vector<Region> regions;
};

// Fills cells, area, bbox and centroid of `region` from its runs and `geometry`.
void Derive(const grid::GridGeometry& geometry, Region* region);

// changes.json text (deterministic); checks the set as the reader does.
std::string EncodeChangesJson(const ChangeSet& set, const std::filesystem::path& name);
// Parses and checks changes.json: format and version, the geometry, every region's runs within
// the grid, in order and disjoint, its session indices, and its stated cells, area, box and
// centroid against its runs. Errors name the file and the JSON pointer (or the byte offset).
ChangeSet DecodeChangesJson(std::string_view text, const std::filesystem::path& name);
void WriteChangesJson(const std::filesystem::path& path, const ChangeSet& set);
ChangeSet ReadChangesJson(const std::filesystem::path& path);

// changes.pgm of a set: region cells by kind (a later transition over an earlier one), then
// `compared[i]` (row-major, row 0 = lowest y; one byte per cell of set.geometry) unchanged,
// else not compared.
grid::PgmImage ChangesImage(const ChangeSet& set, const std::vector<uint8_t>& compared);

}  // namespace strata::changes
