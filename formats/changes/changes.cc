#include "formats/changes/changes.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "common/error.h"
#include "common/file_io.h"

namespace strata::changes {
namespace fs = std::filesystem;

namespace {

constexpr int64_t kMaxSessions = 1 << 16;

[[noreturn]] void Fail(const fs::path& name, const std::string& where, const std::string& what) {
  throw ErrorInFile(name, (where.empty() ? std::string("/") : where) + ": " + what);
}

// Relative agreement of a stated number with the one derived from the runs.
bool Agrees(double stated, double derived) {
  return std::abs(stated - derived) <= 1e-9 * std::max(1.0, std::abs(derived));
}

// The checks the writer and the reader share: the geometry, the sessions, each region's session
// indices and runs (within the grid, row-major, disjoint, not touching within a row), and the
// derived figures against the runs.
void Check(const ChangeSet& set, const fs::path& name) {
  const grid::GridGeometry& g = set.geometry;
  if (!(g.resolution_m > 0) || !std::isfinite(g.resolution_m) || !g.origin_m.allFinite()) {
    Fail(name, "/grid", "resolution_m must be a finite number > 0 and origin_m finite");
  }
  grid::CheckGeometry(g, name);
  if (set.sessions.size() < 2 || set.sessions.size() > kMaxSessions) {
    Fail(name, "/sessions",
         "expected 2.." + std::to_string(kMaxSessions) + " sessions, got " +
             std::to_string(set.sessions.size()));
  }
  const int sessions = static_cast<int>(set.sessions.size());
  for (size_t i = 0; i < set.sessions.size(); ++i) {
    const grid::GridGeometry& s = set.sessions[i].geometry;
    if (!Agrees(s.resolution_m, g.resolution_m) || s.width < 1 || s.height < 1) {
      Fail(name, "/sessions/" + std::to_string(i) + "/grid",
           "a session's grid must have the common resolution and at least one cell");
    }
  }
  for (size_t i = 0; i < set.regions.size(); ++i) {
    const Region& r = set.regions[i];
    const std::string w = "/regions/" + std::to_string(i);
    if (r.from_session < 0 || r.to_session >= sessions || r.from_session >= r.to_session) {
      Fail(name, w,
           "from_session " + std::to_string(r.from_session) + " and to_session " +
               std::to_string(r.to_session) + " must satisfy 0 <= from < to < " +
               std::to_string(sessions));
    }
    if (r.runs.empty()) Fail(name, w + "/runs", "a region holds at least one run of cells");
    for (size_t k = 0; k < r.runs.size(); ++k) {
      const CellRun& run = r.runs[k];
      const std::string wr = w + "/runs/" + std::to_string(k);
      if (run.y < 0 || run.y >= g.height || run.x_begin < 0 || run.x_begin >= run.x_end ||
          run.x_end > g.width) {
        Fail(name, wr,
             "[row, first, end] must satisfy 0 <= row < " + std::to_string(g.height) +
                 " and 0 <= first < end <= " + std::to_string(g.width));
      }
      if (k > 0) {
        const CellRun& prev = r.runs[k - 1];
        if (run.y < prev.y || (run.y == prev.y && run.x_begin <= prev.x_end)) {
          Fail(name, wr,
               "runs must be in row-major order, disjoint and not touching the previous run");
        }
      }
    }
    Region derived = r;
    Derive(g, &derived);
    if (r.cells != derived.cells) {
      Fail(
          name, w + "/cells",
          "states " + std::to_string(r.cells) + ", the runs hold " + std::to_string(derived.cells));
    }
    if (!Agrees(r.area_m2, derived.area_m2)) {
      Fail(name, w + "/area_m2", "differs from cells * resolution_m^2");
    }
    for (int a = 0; a < 2; ++a) {
      if (!Agrees(r.bbox_min_m[a], derived.bbox_min_m[a]) ||
          !Agrees(r.bbox_max_m[a], derived.bbox_max_m[a])) {
        Fail(name, w + "/bbox_m", "differs from the box of the runs' cells");
      }
      if (!Agrees(r.centroid_m[a], derived.centroid_m[a])) {
        Fail(name, w + "/centroid_m", "differs from the mean of the runs' cell centres");
      }
    }
  }
  const CellCounts& c = set.counts;
  if (c.compared < 0 || c.flipped < 0 || c.beyond_tolerance < 0 || c.in_regions < 0 ||
      c.compared > int64_t{g.width} * g.height || c.flipped < c.beyond_tolerance ||
      c.beyond_tolerance < c.in_regions) {
    Fail(name, "/cells",
         "counts must satisfy 0 <= in_regions <= beyond_tolerance <= flipped and compared <= the "
         "grid's cells");
  }
}

Json Vec2(const Eigen::Vector2d& v) { return Json::array({v.x(), v.y()}); }

Json GeometryJson(const grid::GridGeometry& g) {
  return {{"resolution_m", g.resolution_m},
          {"origin_m", Vec2(g.origin_m)},
          {"width", g.width},
          {"height", g.height}};
}

// Strict reading of one JSON object: each key read is marked and Done() refuses any other, so a
// misspelt key is an error rather than a silent default.
class Fields {
 public:
  Fields(const Json& json, const fs::path& name, std::string where)
      : json_(json), name_(name), where_(std::move(where)) {
    if (!json.is_object()) Fail(name_, where_, "expected an object");
  }
  const Json& At(const char* key) {
    used_.push_back(key);
    const auto it = json_.find(key);
    if (it == json_.end()) Fail(name_, Where(key), "required field missing");
    return *it;
  }
  double Number(const char* key) {
    const Json& v = At(key);
    if (!v.is_number() || !std::isfinite(v.get<double>())) {
      Fail(name_, Where(key), "expected a finite number");
    }
    return v.get<double>();
  }
  int64_t Integer(const char* key, int64_t min, int64_t max) {
    const Json& v = At(key);
    if (!v.is_number_integer() || v.get<int64_t>() < min || v.get<int64_t>() > max) {
      Fail(name_, Where(key),
           "expected an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
    }
    return v.get<int64_t>();
  }
  std::string String(const char* key) {
    const Json& v = At(key);
    if (!v.is_string()) Fail(name_, Where(key), "expected a string");
    return v.get<std::string>();
  }
  Eigen::Vector2d Vector2(const char* key) { return Numbers(key, 2).head<2>(); }
  Eigen::Vector4d Vector4(const char* key) { return Numbers(key, 4); }
  const Json& Array(const char* key) {
    const Json& v = At(key);
    if (!v.is_array()) Fail(name_, Where(key), "expected an array");
    return v;
  }
  std::string Where(const char* key) const { return where_ + "/" + key; }
  void Done() const {
    for (auto it = json_.begin(); it != json_.end(); ++it) {
      if (std::find(used_.begin(), used_.end(), it.key()) == used_.end()) {
        Fail(name_, where_ + "/" + it.key(), "unknown key");
      }
    }
  }

 private:
  Eigen::Vector4d Numbers(const char* key, int n) {
    const Json& v = At(key);
    if (!v.is_array() || static_cast<int>(v.size()) != n) {
      Fail(name_, Where(key), "expected an array of " + std::to_string(n) + " numbers");
    }
    Eigen::Vector4d out = Eigen::Vector4d::Zero();
    for (int i = 0; i < n; ++i) {
      if (!v[i].is_number() || !std::isfinite(v[i].get<double>())) {
        Fail(name_, Where(key) + "/" + std::to_string(i), "expected a finite number");
      }
      out[i] = v[i].get<double>();
    }
    return out;
  }

  const Json& json_;
  const fs::path& name_;
  std::string where_;
  std::vector<std::string> used_;
};

grid::GridGeometry ParseGeometry(Fields f) {
  grid::GridGeometry g;
  g.resolution_m = f.Number("resolution_m");
  g.origin_m = f.Vector2("origin_m");
  g.width = static_cast<int>(f.Integer("width", 1, grid::kMaxSide));
  g.height = static_cast<int>(f.Integer("height", 1, grid::kMaxSide));
  f.Done();
  return g;
}

}  // namespace

const char* KindName(Kind kind) { return kind == Kind::kAppeared ? "appeared" : "disappeared"; }

void Derive(const grid::GridGeometry& g, Region* r) {
  r->cells = 0;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  int x_lo = std::numeric_limits<int>::max(), y_lo = x_lo;
  int x_hi = std::numeric_limits<int>::min(), y_hi = x_hi;
  for (const CellRun& run : r->runs) {
    const int64_t n = run.x_end - run.x_begin;
    r->cells += n;
    // Sum of the cell centres' x over the run: n * (mean of first and last centre).
    sum.x() += n * (0.5 * (run.x_begin + run.x_end - 1) + 0.5);
    sum.y() += n * (run.y + 0.5);
    x_lo = std::min(x_lo, run.x_begin);
    x_hi = std::max(x_hi, run.x_end);
    y_lo = std::min(y_lo, run.y);
    y_hi = std::max(y_hi, run.y + 1);
  }
  const double res = g.resolution_m;
  r->area_m2 = static_cast<double>(r->cells) * res * res;
  if (r->cells == 0) {
    r->bbox_min_m = r->bbox_max_m = r->centroid_m = g.origin_m;
    return;
  }
  r->bbox_min_m = g.origin_m + res * Eigen::Vector2d(x_lo, y_lo);
  r->bbox_max_m = g.origin_m + res * Eigen::Vector2d(x_hi, y_hi);
  r->centroid_m = g.origin_m + res * sum / static_cast<double>(r->cells);
}

std::string EncodeChangesJson(const ChangeSet& set, const fs::path& name) {
  Check(set, name);
  Json json = Json::object();
  json["format"] = kFormat;
  json["version"] = kVersion;
  json["frame"] = set.frame;
  json["grid"] = GeometryJson(set.geometry);
  json["image"] = "changes.pgm";
  Json sessions = Json::array();
  for (size_t i = 0; i < set.sessions.size(); ++i) {
    const Session& s = set.sessions[i];
    sessions.push_back({{"index", i},
                        {"grid_sha256", s.grid_sha256},
                        {"grid", GeometryJson(s.geometry)},
                        {"free_cells", s.free_cells},
                        {"occupied_cells", s.occupied_cells}});
  }
  json["sessions"] = std::move(sessions);
  json["thresholds"] = set.thresholds;
  json["cells"] = {{"compared", set.counts.compared},
                   {"flipped", set.counts.flipped},
                   {"beyond_tolerance", set.counts.beyond_tolerance},
                   {"in_regions", set.counts.in_regions}};
  Json regions = Json::array();
  for (size_t i = 0; i < set.regions.size(); ++i) {
    const Region& r = set.regions[i];
    Json runs = Json::array();
    for (const CellRun& run : r.runs) runs.push_back(Json::array({run.y, run.x_begin, run.x_end}));
    regions.push_back({{"id", i + 1},
                       {"kind", KindName(r.kind)},
                       {"from_session", r.from_session},
                       {"to_session", r.to_session},
                       {"cells", r.cells},
                       {"area_m2", r.area_m2},
                       {"bbox_m", Json::array({r.bbox_min_m.x(), r.bbox_min_m.y(), r.bbox_max_m.x(),
                                               r.bbox_max_m.y()})},
                       {"centroid_m", Vec2(r.centroid_m)},
                       {"runs", std::move(runs)}});
  }
  json["regions"] = std::move(regions);
  return json.dump(2) + "\n";
}

ChangeSet DecodeChangesJson(std::string_view text, const fs::path& name) {
  const Json json = ParseJson(std::string(text), name);
  Fields root(json, name, "");
  const std::string format = root.String("format");
  if (format != kFormat) {
    Fail(name, "/format", "expected \"" + std::string(kFormat) + "\", got \"" + format + "\"");
  }
  const Json& version = root.At("version");
  if (!version.is_number_integer() || version.get<int64_t>() != kVersion) {
    Fail(name, "/version",
         "version " + version.dump() + " of strata.changes is not supported (this build reads 1)");
  }
  ChangeSet set;
  set.frame = root.String("frame");
  if (set.frame.empty()) Fail(name, "/frame", "expected a frame name");
  set.geometry = ParseGeometry(Fields(root.At("grid"), name, "/grid"));
  if (root.String("image") != "changes.pgm") Fail(name, "/image", "expected \"changes.pgm\"");
  const Json& sessions = root.Array("sessions");
  if (sessions.size() > kMaxSessions) Fail(name, "/sessions", "too many sessions");
  for (size_t i = 0; i < sessions.size(); ++i) {
    const std::string w = "/sessions/" + std::to_string(i);
    Fields f(sessions[i], name, w);
    if (f.Integer("index", 0, kMaxSessions) != static_cast<int64_t>(i)) {
      Fail(name, w + "/index", "expected " + std::to_string(i) + " (sessions in order)");
    }
    Session s;
    s.grid_sha256 = f.String("grid_sha256");
    s.geometry = ParseGeometry(Fields(f.At("grid"), name, w + "/grid"));
    s.free_cells = f.Integer("free_cells", 0, grid::kMaxCells);
    s.occupied_cells = f.Integer("occupied_cells", 0, grid::kMaxCells);
    f.Done();
    set.sessions.push_back(std::move(s));
  }
  const Json& thresholds = root.At("thresholds");
  if (!thresholds.is_object()) Fail(name, "/thresholds", "expected an object");
  set.thresholds = thresholds;
  {
    Fields f(root.At("cells"), name, "/cells");
    set.counts.compared = f.Integer("compared", 0, grid::kMaxCells);
    set.counts.flipped = f.Integer("flipped", 0, grid::kMaxCells);
    set.counts.beyond_tolerance = f.Integer("beyond_tolerance", 0, grid::kMaxCells);
    set.counts.in_regions = f.Integer("in_regions", 0, grid::kMaxCells);
    f.Done();
  }
  const Json& regions = root.Array("regions");
  // Every region holds a cell of its own at least: more regions than cells is corrupt.
  if (regions.size() > static_cast<size_t>(set.geometry.width) * set.geometry.height) {
    Fail(name, "/regions", "more regions than the grid has cells");
  }
  int64_t runs_total = 0;
  for (size_t i = 0; i < regions.size(); ++i) {
    const std::string w = "/regions/" + std::to_string(i);
    Fields f(regions[i], name, w);
    if (f.Integer("id", 1, grid::kMaxCells) != static_cast<int64_t>(i) + 1) {
      Fail(name, w + "/id", "expected " + std::to_string(i + 1) + " (ids count from 1 in order)");
    }
    Region r;
    const std::string kind = f.String("kind");
    if (kind == "appeared") {
      r.kind = Kind::kAppeared;
    } else if (kind == "disappeared") {
      r.kind = Kind::kDisappeared;
    } else {
      Fail(name, w + "/kind", "expected \"appeared\" or \"disappeared\", got \"" + kind + "\"");
    }
    r.from_session = static_cast<int>(f.Integer("from_session", 0, kMaxSessions));
    r.to_session = static_cast<int>(f.Integer("to_session", 0, kMaxSessions));
    r.cells = f.Integer("cells", 0, grid::kMaxCells);
    r.area_m2 = f.Number("area_m2");
    const Eigen::Vector4d box = f.Vector4("bbox_m");
    r.bbox_min_m = box.head<2>();
    r.bbox_max_m = box.tail<2>();
    r.centroid_m = f.Vector2("centroid_m");
    const Json& runs = f.Array("runs");
    runs_total += static_cast<int64_t>(runs.size());
    if (runs_total > int64_t{set.geometry.width} * set.geometry.height) {
      Fail(name, w + "/runs", "more runs than the grid has cells");
    }
    for (size_t k = 0; k < runs.size(); ++k) {
      const Json& run = runs[k];
      const bool ints = run.is_array() && run.size() == 3 &&
                        std::all_of(run.begin(), run.end(), [](const Json& v) {
                          return v.is_number_integer() && v.get<int64_t>() >= 0 &&
                                 v.get<int64_t>() <= grid::kMaxSide;
                        });
      if (!ints) {
        Fail(name, w + "/runs/" + std::to_string(k),
             "expected [row, first, end], three integers in [0, " + std::to_string(grid::kMaxSide) +
                 "]");
      }
      r.runs.push_back({static_cast<int>(run[0].get<int64_t>()),
                        static_cast<int>(run[1].get<int64_t>()),
                        static_cast<int>(run[2].get<int64_t>())});
    }
    f.Done();
    set.regions.push_back(std::move(r));
  }
  root.Done();
  Check(set, name);
  return set;
}

void WriteChangesJson(const fs::path& path, const ChangeSet& set) {
  WriteFileAtomic(path, EncodeChangesJson(set, path));
}

ChangeSet ReadChangesJson(const fs::path& path) {
  return DecodeChangesJson(ReadFileText(path), path);
}

grid::PgmImage ChangesImage(const ChangeSet& set, const std::vector<uint8_t>& compared) {
  const grid::GridGeometry& g = set.geometry;
  const size_t cells = static_cast<size_t>(g.width) * g.height;
  if (compared.size() != cells) {
    throw Error("changes image: " + std::to_string(compared.size()) +
                " compared flags for a grid of " + std::to_string(cells) + " cells");
  }
  grid::PgmImage image;
  image.width = g.width;
  image.height = g.height;
  char line[160];
  std::snprintf(line, sizeof line, "resolution_m %.17g", g.resolution_m);
  image.comments = {kImageComment, line};
  std::snprintf(line, sizeof line, "origin_m %.17g %.17g", g.origin_m.x(), g.origin_m.y());
  image.comments.push_back(line);
  image.comments.push_back("pixels: 0 appeared, 128 disappeared, 254 unchanged, 205 not compared");
  image.pixels.assign(cells, kPixelNotCompared);
  auto pixel = [&](int x, int y) -> uint8_t& {
    return image.pixels[static_cast<size_t>(g.height - 1 - y) * g.width + x];
  };
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      if (compared[static_cast<size_t>(y) * g.width + x]) pixel(x, y) = kPixelUnchanged;
    }
  }
  // Regions are in the order of their later session, so a later transition is drawn last.
  for (const Region& r : set.regions) {
    const uint8_t value = r.kind == Kind::kAppeared ? kPixelAppeared : kPixelDisappeared;
    for (const CellRun& run : r.runs) {
      for (int x = run.x_begin; x < run.x_end; ++x) pixel(x, run.y) = value;
    }
  }
  return image;
}

}  // namespace strata::changes
