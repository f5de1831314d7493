#include "stages/changes/changes.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <tuple>

#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "common/version.h"

namespace strata::changes {
namespace fs = std::filesystem;

namespace {

constexpr const char* kTool = "strata-changes";
constexpr uint8_t kUnknown = 0, kFree = 1, kOccupied = 2;

std::string Format(double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.9g", v);
  return buffer;
}

// Whole cells in `length_m`, tolerating the rounding of a length given as a multiple of the
// resolution (0.1 / 0.05 = 1.9999999999999998).
int CellsIn(double length_m, double resolution_m) {
  return static_cast<int>(std::floor(length_m / resolution_m + 1e-6));
}

// The integer lattice offset of `origin` from `base` in cells; Error when it is not whole.
Eigen::Vector2i LatticeOffset(const Eigen::Vector2d& origin, const Eigen::Vector2d& base,
                              double resolution_m, const fs::path& name,
                              const fs::path& first_name) {
  const Eigen::Vector2d cells = (origin - base) / resolution_m;
  const Eigen::Vector2d rounded = cells.array().round().matrix();
  if ((cells - rounded).cwiseAbs().maxCoeff() > 1e-4) {
    throw ErrorInFile(name, "origin (" + Format(origin.x()) + ", " + Format(origin.y()) +
                                ") is not on the lattice of " + first_name.string() + " (origin (" +
                                Format(base.x()) + ", " + Format(base.y()) + "), cells of " +
                                Format(resolution_m) + " m): offset (" + Format(cells.x()) + ", " +
                                Format(cells.y()) +
                                ") cells; rasterize every session on one lattice");
  }
  return rounded.cast<int>();
}

// For each cell, whether any occupied cell of `state` lies within Chebyshev distance r: the
// occupied mask dilated by a (2r+1)^2 square, as two running-window passes.
std::vector<uint8_t> OccupiedNear(const std::vector<uint8_t>& state, int width, int height, int r) {
  std::vector<uint8_t> rows(state.size(), 0), out(state.size(), 0);
  for (int y = 0; y < height; ++y) {
    const size_t row = static_cast<size_t>(y) * width;
    int count = 0;  // occupied cells in [x - r, x + r] of this row
    for (int x = 0; x < std::min(r, width); ++x) count += state[row + x] == kOccupied;
    for (int x = 0; x < width; ++x) {
      if (x + r < width) count += state[row + x + r] == kOccupied;
      if (x - r - 1 >= 0) count -= state[row + x - r - 1] == kOccupied;
      rows[row + x] = count > 0;
    }
  }
  for (int x = 0; x < width; ++x) {
    int count = 0;
    for (int y = 0; y < std::min(r, height); ++y) count += rows[static_cast<size_t>(y) * width + x];
    for (int y = 0; y < height; ++y) {
      if (y + r < height) count += rows[static_cast<size_t>(y + r) * width + x];
      if (y - r - 1 >= 0) count -= rows[static_cast<size_t>(y - r - 1) * width + x];
      out[static_cast<size_t>(y) * width + x] = count > 0;
    }
  }
  return out;
}

// Session b's grid laid on session a's, tile by tile: the whole-cell shift s with b(x + s) ~ a(x)
// that puts the most of b's occupied cells on a's within `radius` cells, searched over each tile
// and a border of `border` cells around it. Two sessions' maps disagree by a few centimetres
// that vary across the building (each trajectory's own error); laid on each other, their walls
// meet and the tolerance needs to cover only what is left.
class ShiftField {
 public:
  ShiftField(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b, int width, int height,
             int tile, int border, int radius)
      : width_(width), height_(height), tile_(tile) {
    tiles_x_ = (width + tile - 1) / tile;
    tiles_y_ = (height + tile - 1) / tile;
    shifts_.assign(static_cast<size_t>(tiles_x_) * tiles_y_, Eigen::Vector2i::Zero());
    if (radius <= 0) return;
    for (int ty = 0; ty < tiles_y_; ++ty) {
      for (int tx = 0; tx < tiles_x_; ++tx) {
        const int x0 = std::max(0, tx * tile - border),
                  x1 = std::min(width, (tx + 1) * tile + border);
        const int y0 = std::max(0, ty * tile - border),
                  y1 = std::min(height, (ty + 1) * tile + border);
        // Ties go to the smallest shift (then the first in row-major order): no shift unless the
        // obstacles say so.
        int64_t best_score = 0;
        int best_norm = 0;
        Eigen::Vector2i best = Eigen::Vector2i::Zero();
        for (int sy = -radius; sy <= radius; ++sy) {
          for (int sx = -radius; sx <= radius; ++sx) {
            int64_t score = 0;
            for (int y = std::max(y0, -sy); y < std::min(y1, height - sy); ++y) {
              const size_t row = static_cast<size_t>(y) * width;
              const size_t row_b = static_cast<size_t>(y + sy) * width;
              for (int x = std::max(x0, -sx); x < std::min(x1, width - sx); ++x) {
                score += a[row + x] == kOccupied && b[row_b + x + sx] == kOccupied;
              }
            }
            const int norm = sx * sx + sy * sy;
            if (score > best_score || (score == best_score && norm < best_norm)) {
              best_score = score;
              best_norm = norm;
              best = {sx, sy};
            }
          }
        }
        shifts_[static_cast<size_t>(ty) * tiles_x_ + tx] = best;
      }
    }
  }
  // The shift at cell c (row-major index).
  Eigen::Vector2i At(size_t c) const {
    const int x = static_cast<int>(c % width_), y = static_cast<int>(c / width_);
    return shifts_[static_cast<size_t>(y / tile_) * tiles_x_ + x / tile_];
  }
  // The cell index of c moved by s, or -1 outside the lattice.
  int64_t Moved(size_t c, const Eigen::Vector2i& s) const {
    const int x = static_cast<int>(c % width_) + s.x(), y = static_cast<int>(c / width_) + s.y();
    if (x < 0 || y < 0 || x >= width_ || y >= height_) return -1;
    return int64_t{y} * width_ + x;
  }

 private:
  int width_, height_, tile_, tiles_x_ = 0, tiles_y_ = 0;
  std::vector<Eigen::Vector2i> shifts_;
};

// A transition: which kind of flip between which two sessions.
using Transition = std::tuple<int, int, Kind>;  // from, to, kind

// The runs of cells (row-major indices, ascending) of a grid `width` wide.
std::vector<CellRun> RunsOf(const std::vector<int64_t>& cells, int width) {
  std::vector<CellRun> runs;
  for (int64_t c : cells) {
    const int y = static_cast<int>(c / width), x = static_cast<int>(c % width);
    if (!runs.empty() && runs.back().y == y && runs.back().x_end == x) {
      ++runs.back().x_end;
    } else {
      runs.push_back({y, x, x + 1});
    }
  }
  return runs;
}

}  // namespace

const cli::OptionTable<Options>& OptionTable() {
  static const cli::OptionTable<Options> table = {
      {"occupied_min", "--occupied-min", &Options::occupied_min,
       "A cell is occupied at this value (0..100) or above"},
      {"free_max", "--free-max", &Options::free_max,
       "A cell is free at this value or below; between, and unknown cells, are not compared"},
      {"tolerance_m", "--tolerance", &Options::tolerance_m,
       "A flip counts only this far (m) from any cell the other session saw occupied"},
      {"register_m", "--register", &Options::register_m,
       "Lay each session's grid on the previous one's tile by tile, shifting by up to this much "
       "(m; 0: no registration)"},
      {"register_tile_m", "--register-tile", &Options::register_tile_m,
       "Side of the registration tiles (m); each is matched with a border of half a tile"},
      {"link_m", "--link", &Options::link_m,
       "Changed cells this close (m, Chebyshev; at least the 8 neighbours) join one region"},
      {"min_area_m2", "--min-area", &Options::min_area_m2, "Smaller regions are noise (m^2)"},
  };
  return table;
}

Comparison Compare(const std::vector<grid::OccupancyGrid>& grids,
                   const std::vector<fs::path>& names, const Options& options) {
  if (grids.size() < 2) throw UsageError("strata-changes compares at least two sessions' grids");
  if (names.size() != grids.size()) throw Error("Compare: one name per grid expected");
  if (options.free_max < 0 || options.occupied_min > 100 ||
      options.free_max >= options.occupied_min) {
    throw UsageError(
        "--free-max and --occupied-min must satisfy 0 <= free-max < occupied-min "
        "<= 100");
  }
  if (!(options.tolerance_m >= 0) || !(options.link_m >= 0) || !(options.min_area_m2 >= 0) ||
      !(options.register_m >= 0) ||
      !std::isfinite(options.tolerance_m + options.link_m + options.min_area_m2 +
                     options.register_m + options.register_tile_m)) {
    throw UsageError("--tolerance, --register, --link and --min-area must be finite and >= 0");
  }
  if (!(options.register_tile_m > 0)) throw UsageError("--register-tile must be > 0");
  const double res = grids[0].resolution_m;
  for (size_t i = 1; i < grids.size(); ++i) {
    if (std::abs(grids[i].resolution_m - res) > 1e-9 * res) {
      throw ErrorInFile(names[i], "resolution " + Format(grids[i].resolution_m) +
                                      " m differs from " + names[0].string() + "'s " + Format(res) +
                                      " m; rasterize every session at one resolution");
    }
  }
  // The common lattice: the union of the grids' extents, on the first grid's cells.
  std::vector<Eigen::Vector2i> offsets;
  Eigen::Vector2i lo(0, 0), hi(grids[0].width, grids[0].height);
  for (size_t i = 0; i < grids.size(); ++i) {
    offsets.push_back(LatticeOffset(grids[i].origin_m, grids[0].origin_m, res, names[i], names[0]));
    lo = lo.cwiseMin(offsets.back());
    hi = hi.cwiseMax(offsets.back() + Eigen::Vector2i(grids[i].width, grids[i].height));
  }
  Comparison out;
  ChangeSet& set = out.set;
  grid::GridGeometry& g = set.geometry;
  g.resolution_m = res;
  g.width = hi.x() - lo.x();
  g.height = hi.y() - lo.y();
  if (int64_t{g.width} * g.height > grid::kMaxCells || g.width > grid::kMaxSide ||
      g.height > grid::kMaxSide) {
    throw ErrorInFile(names[0], "the grids together span " + std::to_string(g.width) + " x " +
                                    std::to_string(g.height) +
                                    " cells, more than a grid may hold: are they in one frame?");
  }
  // The origin of the grid that sets each lower edge, as its file gives it (no rounding drift).
  g.origin_m = grids[0].origin_m + res * lo.cast<double>();
  for (size_t i = 0; i < grids.size(); ++i) {
    if (offsets[i].x() == lo.x()) g.origin_m.x() = grids[i].origin_m.x();
    if (offsets[i].y() == lo.y()) g.origin_m.y() = grids[i].origin_m.y();
  }
  const size_t cells = static_cast<size_t>(g.width) * g.height;

  // Each session's state per common cell, and where its obstacles are near.
  const int tolerance = CellsIn(options.tolerance_m, res);
  std::vector<std::vector<uint8_t>> state(grids.size()), near(grids.size());
  for (size_t i = 0; i < grids.size(); ++i) {
    const grid::OccupancyGrid& s = grids[i];
    Session session;
    session.geometry = s.geometry();
    state[i].assign(cells, kUnknown);
    const int dx = offsets[i].x() - lo.x(), dy = offsets[i].y() - lo.y();
    for (int y = 0; y < s.height; ++y) {
      for (int x = 0; x < s.width; ++x) {
        const int v = s.at(x, y);
        uint8_t& c = state[i][static_cast<size_t>(y + dy) * g.width + x + dx];
        if (v >= options.occupied_min) {
          c = kOccupied;
          ++session.occupied_cells;
        } else if (v >= 0 && v <= options.free_max) {
          c = kFree;
          ++session.free_cells;
        }
      }
    }
    near[i] = OccupiedNear(state[i], g.width, g.height, tolerance);
    set.sessions.push_back(std::move(session));
  }

  // Flips between consecutive observations of each cell, kept beyond the tolerance of the other
  // session's obstacles where the registration lays them.
  const int tile = std::max(1, CellsIn(options.register_tile_m, res));
  const int radius = CellsIn(options.register_m, res);
  std::map<std::pair<int, int>, ShiftField> fields;  // per (earlier, later) session
  auto field = [&](int a, int b) -> const ShiftField& {
    auto it = fields.find({a, b});
    if (it == fields.end()) {
      it = fields
               .emplace(std::make_pair(a, b),
                        ShiftField(state[a], state[b], g.width, g.height, tile, tile / 2, radius))
               .first;
    }
    return it->second;
  };
  std::map<Transition, std::vector<int64_t>> candidates;  // cells ascending per transition
  out.compared.assign(cells, 0);
  for (size_t c = 0; c < cells; ++c) {
    int last = -1, observed = 0;
    for (int i = 0; i < static_cast<int>(grids.size()); ++i) {
      const uint8_t s = state[i][c];
      if (s == kUnknown) continue;
      ++observed;
      if (last >= 0 && state[last][c] != s) {
        ++set.counts.flipped;
        const bool appeared = s == kOccupied;
        // The session of the flip that saw the cell free must see no obstacle near it: near
        // where the registration puts the cell in that session (b(x + s) ~ a(x)).
        const ShiftField& f = field(last, i);
        const Eigen::Vector2i shift = f.At(c);
        const int free_session = appeared ? last : i;
        const int64_t there = f.Moved(c, appeared ? Eigen::Vector2i(-shift) : shift);
        if (there < 0 || !near[free_session][static_cast<size_t>(there)]) {
          ++set.counts.beyond_tolerance;
          candidates[{last, i, appeared ? Kind::kAppeared : Kind::kDisappeared}].push_back(
              static_cast<int64_t>(c));
        }
      }
      last = i;
    }
    if (observed >= 2) {
      out.compared[c] = 1;
      ++set.counts.compared;
    }
  }

  // Regions: the candidates of one transition linked within link_m, in row-major seed order.
  const int link = std::max(1, CellsIn(options.link_m, res));
  std::vector<int32_t> mark(cells, -1);  // -2 candidate of the transition at hand, >= 0 region
  for (const auto& [transition, list] : candidates) {
    for (int64_t c : list) mark[c] = -2;
    for (int64_t seed : list) {
      if (mark[seed] != -2) continue;
      std::vector<int64_t> members = {seed};
      mark[seed] = 0;
      for (size_t k = 0; k < members.size(); ++k) {
        const int y = static_cast<int>(members[k] / g.width);
        const int x = static_cast<int>(members[k] % g.width);
        for (int ny = std::max(0, y - link); ny <= std::min(g.height - 1, y + link); ++ny) {
          for (int nx = std::max(0, x - link); nx <= std::min(g.width - 1, x + link); ++nx) {
            const int64_t n = int64_t{ny} * g.width + nx;
            if (mark[n] != -2) continue;
            mark[n] = 0;
            members.push_back(n);
          }
        }
      }
      std::sort(members.begin(), members.end());
      Region r;
      std::tie(r.from_session, r.to_session, r.kind) = transition;
      r.runs = RunsOf(members, g.width);
      Derive(g, &r);
      if (r.area_m2 + 1e-12 < options.min_area_m2) continue;
      set.counts.in_regions += r.cells;
      set.regions.push_back(std::move(r));
    }
    for (int64_t c : list) mark[c] = -1;
  }
  std::sort(set.regions.begin(), set.regions.end(), [](const Region& a, const Region& b) {
    return std::make_tuple(a.to_session, a.from_session, a.kind, a.runs[0].y, a.runs[0].x_begin) <
           std::make_tuple(b.to_session, b.from_session, b.kind, b.runs[0].y, b.runs[0].x_begin);
  });
  set.thresholds = OptionTable().ToJson(options);
  return out;
}

ChangeSet Run(const Options& options) {
  if (options.grids.size() < 2) {
    throw UsageError("strata-changes compares at least two sessions' grids");
  }
  std::vector<grid::OccupancyGrid> grids;
  std::vector<fs::path> yamls, images;
  for (const fs::path& given : options.grids) {
    const fs::path yaml = fs::is_directory(given) ? given / "grid.yaml" : given;
    if (!fs::is_regular_file(yaml)) {
      throw ErrorInFile(given, fs::is_directory(given)
                                   ? "holds no grid.yaml (expected strata-rasterize's output)"
                                   : "no such grid YAML");
    }
    const grid::MapYaml header = grid::DecodeMapYaml(ReadFileText(yaml), yaml);
    grids.push_back(grid::ReadMap(yaml));
    yamls.push_back(yaml);
    images.push_back(yaml.parent_path() / header.image);
  }
  Comparison comparison = Compare(grids, yamls, options);
  ChangeSet& set = comparison.set;
  for (size_t i = 0; i < images.size(); ++i) set.sessions[i].grid_sha256 = Sha256OfFile(images[i]);

  EnsureWritableDirectory(options.out);
  std::error_code ec;
  fs::remove(options.out / "manifest.json", ec);
  WriteChangesJson(options.out / "changes.json", set);
  WriteFileAtomic(options.out / "changes.pgm",
                  grid::EncodePgm(ChangesImage(set, comparison.compared)));

  Manifest m;
  m.format = kFormat;
  m.version = kVersion;
  m.tool = kTool;
  m.tool_version = strata::kVersion;
  for (size_t i = 0; i < yamls.size(); ++i) {
    m.AddInput(options.out, yamls[i], "grid");
    m.AddInput(options.out, images[i], "grid_image");
  }
  m.options = OptionTable().ToJson(options);
  m.units = {{"length", "m"}, {"area", "m^2"}};
  m.frames = {{"map", "the frame every compared grid is in (the first session's)"}};
  m.AddFile(options.out, "changes", "changes.json");
  m.AddFile(options.out, "changes_image", "changes.pgm");
  Json summary = {{"sessions", set.sessions.size()}, {"regions", set.regions.size()}};
  for (const Kind kind : {Kind::kAppeared, Kind::kDisappeared}) {
    int64_t n = 0;
    double area = 0;
    for (const Region& r : set.regions) {
      if (r.kind != kind) continue;
      ++n;
      area += r.area_m2;
    }
    summary[std::string(KindName(kind)) + "_regions"] = n;
    summary[std::string(KindName(kind)) + "_m2"] = area;
  }
  m.extra = {{"metrics", {{"changes", summary}}}};
  WriteManifest(options.out, m);
  return set;
}

}  // namespace strata::changes
