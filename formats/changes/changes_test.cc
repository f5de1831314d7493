#include "formats/changes/changes.h"

#include <gtest/gtest.h>

#include <string>

#include "common/error.h"
#include "common/file_io.h"
#include "tests/support/testing.h"

namespace strata::changes {
namespace {
namespace fs = std::filesystem;
using testing::ErrorMessage;

// A file written by hand (not by our writer): a 10 x 8 lattice at 0.5 m from (-1, 2), one
// region of 3 + 2 cells.
constexpr const char* kHandWritten = R"({
  "format": "strata.changes", "version": 1, "frame": "map",
  "grid": {"resolution_m": 0.5, "origin_m": [-1.0, 2.0], "width": 10, "height": 8},
  "image": "changes.pgm",
  "sessions": [
    {"index": 0, "grid_sha256": "aa", "grid": {"resolution_m": 0.5, "origin_m": [-1.0, 2.0],
     "width": 10, "height": 8}, "free_cells": 50, "occupied_cells": 10},
    {"index": 1, "grid_sha256": "bb", "grid": {"resolution_m": 0.5, "origin_m": [0.0, 2.5],
     "width": 6, "height": 5}, "free_cells": 20, "occupied_cells": 4}
  ],
  "thresholds": {"min_area_m2": 0.5},
  "cells": {"compared": 30, "flipped": 9, "beyond_tolerance": 6, "in_regions": 5},
  "regions": [
    {"id": 1, "kind": "disappeared", "from_session": 0, "to_session": 1, "cells": 5,
     "area_m2": 1.25, "bbox_m": [0.0, 3.0, 1.5, 4.0], "centroid_m": [0.85, 3.45],
     "runs": [[2, 2, 5], [3, 3, 5]]}
  ]
})";

TEST(ChangesJson, AHandWrittenFileReadsWithItsFiguresChecked) {
  const ChangeSet set = DecodeChangesJson(kHandWritten, "hand.json");
  EXPECT_EQ(set.geometry.width, 10);
  EXPECT_EQ(set.geometry.origin_m, Eigen::Vector2d(-1.0, 2.0));
  ASSERT_EQ(set.sessions.size(), 2u);
  EXPECT_EQ(set.sessions[1].geometry.origin_m, Eigen::Vector2d(0.0, 2.5));
  ASSERT_EQ(set.regions.size(), 1u);
  const Region& r = set.regions[0];
  EXPECT_EQ(r.kind, Kind::kDisappeared);
  EXPECT_EQ(r.runs, (std::vector<CellRun>{{2, 2, 5}, {3, 3, 5}}));
  // Cell centres x: -1 + 0.5 (2.5, 3.5, 4.5, 3.5, 4.5) -> mean 0.85; y: 2 + 0.5 (2.5 x3, 3.5 x2).
  EXPECT_DOUBLE_EQ(r.centroid_m.y(), 2.0 + 0.5 * (3 * 2.5 + 2 * 3.5) / 5);
  EXPECT_EQ(set.counts.in_regions, 5);
}

TEST(ChangesJson, WriteThenReadGivesTheSameSetAndBytes) {
  ChangeSet set = DecodeChangesJson(kHandWritten, "hand.json");
  Region appeared;
  appeared.kind = Kind::kAppeared;
  appeared.runs = {{7, 0, 1}};
  Derive(set.geometry, &appeared);
  EXPECT_EQ(appeared.cells, 1);
  EXPECT_DOUBLE_EQ(appeared.area_m2, 0.25);
  EXPECT_EQ(appeared.bbox_min_m, Eigen::Vector2d(-1.0, 5.5));
  EXPECT_EQ(appeared.bbox_max_m, Eigen::Vector2d(-0.5, 6.0));
  EXPECT_EQ(appeared.centroid_m, Eigen::Vector2d(-0.75, 5.75));
  set.regions.push_back(appeared);
  set.counts.in_regions = 6;
  const fs::path path = testing::ScratchDir() / "changes.json";
  WriteChangesJson(path, set);
  const ChangeSet back = ReadChangesJson(path);
  ASSERT_EQ(back.regions.size(), 2u);
  EXPECT_EQ(back.regions[1].runs, appeared.runs);
  EXPECT_EQ(back.regions[1].kind, Kind::kAppeared);
  EXPECT_EQ(back.thresholds, set.thresholds);
  EXPECT_EQ(EncodeChangesJson(back, path), ReadFileText(path));
}

// kHandWritten with `from` replaced by `to` (once).
std::string Edited(const std::string& from, const std::string& to) {
  std::string text = kHandWritten;
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(ChangesJson, RefusesWhatItCannotTrustNamingTheField) {
  auto error = [](const std::string& text) {
    return ErrorMessage([&] { DecodeChangesJson(text, "c.json"); });
  };
  EXPECT_EQ(error(Edited("\"version\": 1", "\"version\": 2")),
            "c.json: /version: version 2 of strata.changes is not supported (this build reads 1)");
  EXPECT_EQ(error(Edited("\"strata.changes\"", "\"strata.markers\"")),
            "c.json: /format: expected \"strata.changes\", got \"strata.markers\"");
  EXPECT_EQ(error(Edited("\"cells\": 5,", "\"cels\": 5,")),
            "c.json: /regions/0/cells: required field missing");
  EXPECT_EQ(error(Edited("\"cells\": 5,", "\"cells\": 5, \"colour\": 1,")),
            "c.json: /regions/0/colour: unknown key");
  EXPECT_EQ(error(Edited("\"cells\": 5,", "\"cells\": 6,")),
            "c.json: /regions/0/cells: states 6, the runs hold 5");
  EXPECT_EQ(error(Edited("1.25", "1.5")),
            "c.json: /regions/0/area_m2: differs from cells * resolution_m^2");
  EXPECT_EQ(error(Edited("[0.0, 3.0, 1.5, 4.0]", "[0.0, 3.0, 1.5, 4.5]")),
            "c.json: /regions/0/bbox_m: differs from the box of the runs' cells");
  EXPECT_EQ(error(Edited("[0.85, 3.45]", "[0.85, 3.5]")),
            "c.json: /regions/0/centroid_m: differs from the mean of the runs' cell centres");
  EXPECT_EQ(error(Edited("[[2, 2, 5], [3, 3, 5]]", "[[2, 2, 5], [3, 3, 11]]")),
            "c.json: /regions/0/runs/1: [row, first, end] must satisfy 0 <= row < 8 and 0 <= "
            "first < end <= 10");
  EXPECT_EQ(error(Edited("[[2, 2, 5], [3, 3, 5]]", "[[2, 2, 5], [2, 4, 6]]")),
            "c.json: /regions/0/runs/1: runs must be in row-major order, disjoint and not "
            "touching the previous run");
  EXPECT_EQ(error(Edited("[[2, 2, 5], [3, 3, 5]]", "[[2, 2, 5], [3, 3]]")),
            "c.json: /regions/0/runs/1: expected [row, first, end], three integers in [0, 65536]");
  EXPECT_EQ(error(Edited("\"to_session\": 1", "\"to_session\": 0")),
            "c.json: /regions/0: from_session 0 and to_session 0 must satisfy 0 <= from < to < 2");
  EXPECT_EQ(error(Edited("\"disappeared\"", "\"moved\"")),
            "c.json: /regions/0/kind: expected \"appeared\" or \"disappeared\", got \"moved\"");
  EXPECT_EQ(error(Edited("\"id\": 1", "\"id\": 2")),
            "c.json: /regions/0/id: expected 1 (ids count from 1 in order)");
  EXPECT_EQ(error(Edited("\"width\": 10", "\"width\": 0")),
            "c.json: /grid/width: expected an integer in [1, 65536]");
  EXPECT_EQ(error(Edited("\"in_regions\": 5", "\"in_regions\": 7")),
            "c.json: /cells: counts must satisfy 0 <= in_regions <= beyond_tolerance <= flipped "
            "and compared <= the grid's cells");
  EXPECT_CONTAINS(error(std::string(kHandWritten).substr(0, 200)), "c.json: offset ");
}

TEST(ChangesImage, RegionsByKindOverComparedCellsTopRowFirst) {
  const ChangeSet set = DecodeChangesJson(kHandWritten, "hand.json");
  std::vector<uint8_t> compared(80, 0);
  for (int x = 0; x < 10; ++x) compared[2 * 10 + x] = 1;  // row 2 compared
  const grid::PgmImage image = ChangesImage(set, compared);
  ASSERT_EQ(image.width, 10);
  ASSERT_EQ(image.height, 8);
  EXPECT_EQ(image.comments.at(0), "strata.changes 1");
  auto at = [&](int x, int y) { return image.pixels[(7 - y) * 10 + x]; };
  EXPECT_EQ(at(1, 2), kPixelUnchanged);
  EXPECT_EQ(at(2, 2), kPixelDisappeared);
  EXPECT_EQ(at(4, 3), kPixelDisappeared);
  EXPECT_EQ(at(2, 3), kPixelNotCompared);
  EXPECT_EQ(at(5, 2), kPixelUnchanged);
  EXPECT_CONTAINS(ErrorMessage([&] { ChangesImage(set, std::vector<uint8_t>(79)); }),
                  "79 compared flags for a grid of 80 cells");
}

}  // namespace
}  // namespace strata::changes
