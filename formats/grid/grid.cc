#include "formats/grid/grid.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfDoubleAttribute.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStringAttribute.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <set>
#include <sstream>

#include "common/binary.h"
#include "common/error.h"
#include "common/file_io.h"

namespace strata::grid {
namespace fs = std::filesystem;

void CheckGeometry(const GridGeometry& g, const fs::path& name) {
  if (g.width <= 0 || g.height <= 0 || g.width > kMaxSide || g.height > kMaxSide ||
      int64_t{g.width} * g.height > kMaxCells) {
    throw ErrorInFile(name, "grid size " + std::to_string(g.width) + " x " +
                                std::to_string(g.height) + " is outside 1.." +
                                std::to_string(kMaxSide) + " per side");
  }
  if (!(g.resolution_m > 0.0) || !std::isfinite(g.resolution_m)) {
    throw ErrorInFile(name, "resolution must be a positive number of metres");
  }
  if (!g.origin_m.allFinite()) throw ErrorInFile(name, "origin must be finite");
}

// ---------------------------------------------------------------- PGM

std::string EncodePgm(const PgmImage& image) {
  std::string out = "P5\n";
  for (const std::string& c : image.comments) out += "# " + c + "\n";
  out += std::to_string(image.width) + " " + std::to_string(image.height) + "\n255\n";
  out.append(reinterpret_cast<const char*>(image.pixels.data()), image.pixels.size());
  return out;
}

namespace {

bool IsSpace(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
}

// Header tokens of a netpbm file with '#' comments between them.
class PgmHeaderParser {
 public:
  PgmHeaderParser(std::string_view bytes, const fs::path& name) : b_(bytes), name_(name) {}
  // Skips whitespace and comments, collecting comment text.
  void SkipSpace(std::vector<std::string>* comments) {
    while (pos_ < b_.size()) {
      if (IsSpace(b_[pos_])) {
        ++pos_;
      } else if (b_[pos_] == '#') {
        size_t end = b_.find('\n', pos_);
        if (end == std::string_view::npos) end = b_.size();
        std::string text(b_.substr(pos_ + 1, end - pos_ - 1));
        while (!text.empty() && (text.back() == '\r')) text.pop_back();
        if (!text.empty() && text.front() == ' ') text.erase(0, 1);
        comments->push_back(text);
        pos_ = end;
      } else {
        break;
      }
    }
  }
  int64_t Number(const char* what, std::vector<std::string>* comments) {
    SkipSpace(comments);
    const size_t start = pos_;
    int64_t value = 0;
    while (pos_ < b_.size() && b_[pos_] >= '0' && b_[pos_] <= '9') {
      value = value * 10 + (b_[pos_] - '0');
      if (value > (int64_t{1} << 40))
        throw ErrorAtOffset(name_, start, std::string(what) + " is absurdly large");
      ++pos_;
    }
    if (pos_ == start)
      throw ErrorAtOffset(name_, start, std::string("expected ") + what + " (a decimal number)");
    return value;
  }
  size_t pos_ = 0;
  std::string_view b_;
  const fs::path& name_;
};

}  // namespace

PgmImage DecodePgm(std::string_view bytes, const fs::path& name) {
  if (bytes.size() < 2 || bytes[0] != 'P' || bytes[1] != '5') {
    throw ErrorAtOffset(name, 0, "expected the PGM magic 'P5' (binary greymap)");
  }
  PgmImage image;
  PgmHeaderParser p(bytes, name);
  p.pos_ = 2;
  const int64_t width = p.Number("width", &image.comments);
  const int64_t height = p.Number("height", &image.comments);
  const size_t maxval_offset = p.pos_;
  const int64_t maxval = p.Number("maxval", &image.comments);
  if (maxval != 255)
    throw ErrorAtOffset(name, maxval_offset,
                        "expected maxval 255, found " + std::to_string(maxval));
  if (p.pos_ >= bytes.size() || !IsSpace(bytes[p.pos_])) {
    throw ErrorAtOffset(name, p.pos_, "expected one whitespace byte before the pixels");
  }
  ++p.pos_;
  if (width <= 0 || height <= 0 || width > kMaxSide || height > kMaxSide ||
      width * height > kMaxCells) {
    throw ErrorAtOffset(name, 3,
                        "image size " + std::to_string(width) + " x " + std::to_string(height) +
                            " is outside 1.." + std::to_string(kMaxSide) + " per side");
  }
  const uint64_t need = static_cast<uint64_t>(width * height);
  const uint64_t have = bytes.size() - p.pos_;
  if (have < need) {
    throw ErrorAtOffset(name, bytes.size(),
                        "truncated pixels: expected " + std::to_string(need) +
                            " bytes after offset " + std::to_string(p.pos_) + ", found " +
                            std::to_string(have));
  }
  if (have > need) throw ErrorAtOffset(name, p.pos_ + need, "unexpected bytes after the pixels");
  image.width = static_cast<int>(width);
  image.height = static_cast<int>(height);
  image.pixels.assign(bytes.begin() + p.pos_, bytes.end());
  return image;
}

PgmImage ReadPgm(const fs::path& path) {
  const std::string bytes = ReadFileText(path, uint64_t{kMaxCells} + 4096);
  return DecodePgm(bytes, path);
}

// ---------------------------------------------------------------- YAML

namespace {

std::string FormatDouble(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.9g", v);
  std::string s = buf;
  if (s.find_first_of(".eE") == std::string::npos && s.find("inf") == std::string::npos) s += ".0";
  return s;
}

std::string Trim(std::string_view s) {
  size_t a = 0, b = s.size();
  while (a < b && IsSpace(s[a])) ++a;
  while (b > a && IsSpace(s[b - 1])) --b;
  return std::string(s.substr(a, b - a));
}

std::string Unquote(const std::string& s) {
  if (s.size() >= 2 &&
      ((s.front() == '"' && s.back() == '"') || (s.front() == '\'' && s.back() == '\''))) {
    return s.substr(1, s.size() - 2);
  }
  return s;
}

double ParseDouble(const std::string& text, const fs::path& name, int line,
                   const std::string& key) {
  double v = 0;
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(begin, end, v);
  if (ec != std::errc() || ptr != end || !std::isfinite(v)) {
    throw ErrorAtLine(name, line, "expected a number for '" + key + "', found '" + text + "'");
  }
  return v;
}

}  // namespace

std::string EncodeMapYaml(const MapYaml& y) {
  std::ostringstream out;
  out << "# " << (y.format.empty() ? kFormat : y.format) << " "
      << (y.version ? y.version : kVersion) << "\n";
  out << "image: " << y.image << "\n";
  out << "mode: " << y.mode << "\n";
  out << "resolution: " << FormatDouble(y.resolution) << "\n";
  out << "origin: [" << FormatDouble(y.origin[0]) << ", " << FormatDouble(y.origin[1]) << ", "
      << FormatDouble(y.origin[2]) << "]\n";
  out << "negate: " << y.negate << "\n";
  out << "occupied_thresh: " << FormatDouble(y.occupied_thresh) << "\n";
  out << "free_thresh: " << FormatDouble(y.free_thresh) << "\n";
  return out.str();
}

MapYaml DecodeMapYaml(std::string_view text, const fs::path& name) {
  MapYaml y;
  bool have_image = false, have_resolution = false, have_origin = false;
  int line_no = 0;
  size_t pos = 0;
  while (pos <= text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string line(text.substr(pos, end - pos));
    pos = end + 1;
    ++line_no;
    const std::string trimmed = Trim(line);
    if (trimmed.empty()) {
      if (end == text.size()) break;
      continue;
    }
    if (trimmed[0] == '#') {
      if (line_no == 1) {
        std::istringstream in(trimmed.substr(1));
        std::string format;
        int version = 0;
        if (in >> format >> version) {
          y.format = format;
          y.version = version;
        }
      }
      continue;
    }
    // Comments after values.
    std::string body = trimmed;
    const size_t hash = body.find(" #");
    if (hash != std::string::npos) body = Trim(body.substr(0, hash));
    const size_t colon = body.find(':');
    if (colon == std::string::npos) throw ErrorAtLine(name, line_no, "expected 'key: value'");
    const std::string key = Trim(body.substr(0, colon));
    const std::string value = Trim(body.substr(colon + 1));
    if (key == "image") {
      y.image = Unquote(value);
      if (y.image.empty()) throw ErrorAtLine(name, line_no, "expected an image path");
      y.image_line = line_no;
      have_image = true;
    } else if (key == "mode") {
      y.mode = Unquote(value);
      if (y.mode != "trinary" && y.mode != "scale" && y.mode != "raw") {
        throw ErrorAtLine(name, line_no,
                          "expected mode trinary, scale or raw, found '" + y.mode + "'");
      }
    } else if (key == "resolution") {
      y.resolution = ParseDouble(value, name, line_no, key);
      if (y.resolution <= 0) throw ErrorAtLine(name, line_no, "resolution must be positive");
      have_resolution = true;
    } else if (key == "origin") {
      if (value.size() < 2 || value.front() != '[' || value.back() != ']') {
        throw ErrorAtLine(name, line_no, "expected origin as [x, y, yaw]");
      }
      std::vector<std::string> parts;
      std::string inner = value.substr(1, value.size() - 2);
      size_t a = 0;
      while (true) {
        const size_t comma = inner.find(',', a);
        parts.push_back(
            Trim(inner.substr(a, comma == std::string::npos ? std::string::npos : comma - a)));
        if (comma == std::string::npos) break;
        a = comma + 1;
      }
      if (parts.size() != 3) {
        throw ErrorAtLine(name, line_no,
                          "expected exactly three origin values [x, y, yaw], found " +
                              std::to_string(parts.size()));
      }
      for (int i = 0; i < 3; ++i) y.origin[i] = ParseDouble(parts[i], name, line_no, "origin");
      have_origin = true;
    } else if (key == "negate") {
      const double v = ParseDouble(value, name, line_no, key);
      if (v != 0 && v != 1) throw ErrorAtLine(name, line_no, "expected negate 0 or 1");
      y.negate = static_cast<int>(v);
    } else if (key == "occupied_thresh") {
      y.occupied_thresh = ParseDouble(value, name, line_no, key);
    } else if (key == "free_thresh") {
      y.free_thresh = ParseDouble(value, name, line_no, key);
    }
    if (end == text.size()) break;
  }
  if (!have_image) throw ErrorInFile(name, "missing key 'image'");
  if (!have_resolution) throw ErrorInFile(name, "missing key 'resolution'");
  if (!have_origin) throw ErrorInFile(name, "missing key 'origin'");
  return y;
}

// ---------------------------------------------------------------- occupancy maps

uint8_t TrinaryPixel(int8_t cell) {
  // map_saver: cell < 0 or > 100 unknown; cell <= free*100 free; cell >= occ*100 occupied.
  if (cell < 0 || cell > 100) return kPixelUnknown;
  if (cell <= kSaveFreeCell) return kPixelFree;
  if (cell >= kSaveOccupiedCell) return kPixelOccupied;
  return kPixelUnknown;
}

int8_t LoadPixel(uint8_t pixel, const MapYaml& yaml) {
  if (yaml.mode == "raw") return pixel <= 100 ? static_cast<int8_t>(pixel) : kUnknown;
  const double shade = pixel / 255.0;
  const double p = yaml.negate ? shade : 1.0 - shade;
  if (p > yaml.occupied_thresh) return kOccupied;
  if (p < yaml.free_thresh) return kFree;
  if (yaml.mode == "trinary") return kUnknown;
  // scale
  return static_cast<int8_t>(
      std::rint(99.0 * (p - yaml.free_thresh) / (yaml.occupied_thresh - yaml.free_thresh)));
}

namespace {

PgmImage FlipToImage(const GridGeometry& g, const std::vector<uint8_t>& bottom_up,
                     std::vector<std::string> comments) {
  PgmImage image;
  image.width = g.width;
  image.height = g.height;
  image.comments = std::move(comments);
  image.pixels.resize(bottom_up.size());
  for (int row = 0; row < g.height; ++row) {
    std::copy_n(bottom_up.begin() + static_cast<size_t>(row) * g.width, g.width,
                image.pixels.begin() + static_cast<size_t>(g.height - 1 - row) * g.width);
  }
  return image;
}

std::string StemPgm(const std::string& stem) { return stem + ".pgm"; }

void WriteMapFiles(const GridGeometry& g, const std::vector<uint8_t>& bottom_up_pixels,
                   const std::string& format, int version, const std::string& mode,
                   const fs::path& dir, const std::string& stem) {
  CheckGeometry(g, dir / (stem + ".yaml"));
  const PgmImage image = FlipToImage(
      g, bottom_up_pixels,
      {format + " " + std::to_string(version), "resolution_m " + FormatDouble(g.resolution_m)});
  WriteFileAtomic(dir / StemPgm(stem), EncodePgm(image));
  MapYaml y;
  y.image = StemPgm(stem);
  y.mode = mode;
  y.resolution = g.resolution_m;
  y.origin[0] = g.origin_m.x();
  y.origin[1] = g.origin_m.y();
  y.origin[2] = 0.0;
  y.format = format;
  y.version = version;
  WriteFileAtomic(dir / (stem + ".yaml"), EncodeMapYaml(y));
}

struct LoadedMap {
  MapYaml yaml;
  GridGeometry geometry;
  std::vector<uint8_t> bottom_up;  // pixels, row 0 = lowest y
  fs::path image_path;
  size_t header_bytes = 0;  // bytes of the PGM before its pixels
};

LoadedMap LoadMapFiles(const fs::path& yaml_path) {
  LoadedMap m;
  m.yaml = DecodeMapYaml(ReadFileText(yaml_path, 1 << 20), yaml_path);
  if (m.yaml.origin[2] != 0.0)
    throw ErrorInFile(yaml_path, "only origins with yaw 0 are supported");
  fs::path image_path;
  try {
    image_path = ResolveInside(yaml_path.parent_path(), m.yaml.image, yaml_path);
  } catch (const Error& e) {
    // ResolveInside names the file; say which line.
    const std::string what = e.what();
    const std::string prefix = yaml_path.string() + ": ";
    throw ErrorAtLine(yaml_path, m.yaml.image_line,
                      "image " + (what.rfind(prefix, 0) == 0 ? what.substr(prefix.size()) : what));
  }
  const PgmImage image = ReadPgm(image_path);
  m.image_path = image_path;
  m.header_bytes = static_cast<size_t>(fs::file_size(image_path)) - image.pixels.size();
  m.geometry = {m.yaml.resolution, {m.yaml.origin[0], m.yaml.origin[1]}, image.width, image.height};
  m.bottom_up.resize(image.pixels.size());
  for (int row = 0; row < image.height; ++row) {
    std::copy_n(image.pixels.begin() + static_cast<size_t>(image.height - 1 - row) * image.width,
                image.width, m.bottom_up.begin() + static_cast<size_t>(row) * image.width);
  }
  return m;
}

}  // namespace

void WriteMap(const OccupancyGrid& grid, const fs::path& dir, const std::string& stem) {
  if (grid.cells.size() != static_cast<size_t>(grid.width) * std::max(grid.height, 0)) {
    throw Error("grid: " + std::to_string(grid.cells.size()) + " cells for " +
                std::to_string(grid.width) + " x " + std::to_string(grid.height));
  }
  std::vector<uint8_t> pixels(grid.cells.size());
  for (size_t i = 0; i < pixels.size(); ++i) pixels[i] = TrinaryPixel(grid.cells[i]);
  WriteMapFiles(grid.geometry(), pixels, kFormat, kVersion, "trinary", dir, stem);
}

namespace {
// A grid of `geometry` with `cells` cells, all 0, to be filled from a loaded image.
OccupancyGrid EmptyGrid(const GridGeometry& geometry, size_t cells) {
  OccupancyGrid grid;
  grid.resolution_m = geometry.resolution_m;
  grid.origin_m = geometry.origin_m;
  grid.width = geometry.width;
  grid.height = geometry.height;
  grid.cells.resize(cells);
  return grid;
}
}  // namespace

OccupancyGrid ReadMap(const fs::path& yaml_path) {
  const LoadedMap m = LoadMapFiles(yaml_path);
  OccupancyGrid grid = EmptyGrid(m.geometry, m.bottom_up.size());
  for (size_t i = 0; i < grid.cells.size(); ++i) grid.cells[i] = LoadPixel(m.bottom_up[i], m.yaml);
  return grid;
}

int8_t OccupancyOfCost(uint8_t cost) {
  if (cost == kCostFree) return 0;
  if (cost == kCostInscribed) return kCostmapCellInscribed;
  if (cost == kCostLethal) return kCostmapCellLethal;
  if (cost == kCostUnknown) return kUnknown;
  return static_cast<int8_t>(1 + (97 * (cost - 1)) / 251);
}

void WriteCostmap(const Costmap& costmap, const fs::path& dir, const std::string& stem) {
  const GridGeometry& g = costmap.geometry;
  if (costmap.costs.size() != static_cast<size_t>(g.width) * std::max(g.height, 0)) {
    throw Error("costmap: cell count does not match its size");
  }
  std::vector<uint8_t> pixels(costmap.costs.size());
  for (size_t i = 0; i < pixels.size(); ++i) {
    const int8_t cell = OccupancyOfCost(costmap.costs[i]);
    pixels[i] = cell < 0 ? kCostmapPixelUnknown : static_cast<uint8_t>(cell);
  }
  WriteMapFiles(g, pixels, kCostmapFormat, kCostmapVersion, "raw", dir, stem);
}

OccupancyGrid ReadCostmap(const fs::path& yaml_path) {
  const LoadedMap m = LoadMapFiles(yaml_path);
  if (m.yaml.format != kCostmapFormat) {
    throw ErrorAtLine(yaml_path, 1,
                      std::string("expected the format line '# ") + kCostmapFormat + " " +
                          std::to_string(kCostmapVersion) + "'" +
                          (m.yaml.format.empty() ? "" : ", found '" + m.yaml.format + "'"));
  }
  if (m.yaml.version != kCostmapVersion) {
    throw ErrorAtLine(
        yaml_path, 1,
        std::string(kCostmapFormat) + " version " + std::to_string(m.yaml.version) +
            " is not read by this build (it reads " + std::to_string(kCostmapVersion) +
            (m.yaml.version == 1
                 ? "; version 1 held costmap_2d costs 0..255, which nav2's raw mode loads as "
                   "unknown above 100: re-run the stage that wrote it)"
                 : ")"));
  }
  if (m.yaml.mode != "raw") throw ErrorInFile(yaml_path, "expected a costmap in mode raw");
  OccupancyGrid grid = EmptyGrid(m.geometry, m.bottom_up.size());
  for (size_t i = 0; i < grid.cells.size(); ++i) {
    const uint8_t v = m.bottom_up[i];
    if (v > 100 && v != kCostmapPixelUnknown) {
      // Byte offset in the PGM: its header, then the rows top first.
      const size_t row = i / grid.width, col = i % grid.width;
      const size_t image_index = (grid.height - 1 - row) * grid.width + col;
      throw ErrorAtOffset(m.image_path, m.header_bytes + image_index,
                          "costmap pixel " + std::to_string(v) +
                              ": expected 0..100 (nav2 OccupancyGrid values) or 255 (unknown)");
    }
    grid.cells[i] = LoadPixel(v, m.yaml);
  }
  return grid;
}

// ---------------------------------------------------------------- EXR

void WriteLayerExr(const FloatLayer& layer, const fs::path& path) {
  const GridGeometry& g = layer.geometry;
  CheckGeometry(g, path);
  if (layer.values.size() != static_cast<size_t>(g.width) * g.height) {
    throw Error("grid layer: value count does not match its size");
  }
  // Top row first, as the image is viewed.
  std::vector<float> top_down(layer.values.size());
  for (int row = 0; row < g.height; ++row) {
    std::copy_n(layer.values.begin() + static_cast<size_t>(row) * g.width, g.width,
                top_down.begin() + static_cast<size_t>(g.height - 1 - row) * g.width);
  }
  WriteFileAtomicVia(path, [&](const fs::path& temp) {
    Imf::Header header(g.width, g.height);
    header.compression() = Imf::ZIP_COMPRESSION;
    header.channels().insert(layer.channel, Imf::Channel(Imf::FLOAT));
    header.insert("strata.format", Imf::StringAttribute(kLayerFormat));
    header.insert("strata.version", Imf::IntAttribute(kVersion));
    header.insert("strata.resolution_m", Imf::DoubleAttribute(g.resolution_m));
    header.insert("strata.origin_x_m", Imf::DoubleAttribute(g.origin_m.x()));
    header.insert("strata.origin_y_m", Imf::DoubleAttribute(g.origin_m.y()));
    Imf::OutputFile file(temp.c_str(), header, /*numThreads=*/0);
    Imf::FrameBuffer fb;
    fb.insert(layer.channel, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(top_down.data()),
                                        sizeof(float), sizeof(float) * g.width));
    file.setFrameBuffer(fb);
    file.writePixels(g.height);
  });
}

namespace {

// OpenEXR allocates what a header declares before it checks it against the file (a 300-byte file
// whose attribute declares 1.6 GB made OpenEXR 3.1 allocate 1.6 GB), so the header is walked here
// first, every size bounded by the bytes that are really there, before OpenEXR sees the bytes.
//
// Layout (openexr.com, "OpenEXR file layout"): magic 20000630 (76 2f 31 01), a version field (low
// byte 2; flag 0x200 tiled, 0x400 long names, 0x800 deep, 0x1000 multi-part), attributes
// (name NUL, type NUL, int32 size, value) up to an empty name, then one uint64 offset per chunk
// of scanlines, then the chunks.
constexpr uint8_t kExrMagic[4] = {0x76, 0x2f, 0x31, 0x01};
constexpr uint32_t kExrLongNames = 0x400;
// No attribute of a layer comes near this; larger declared sizes are refused as absurd.
constexpr int64_t kMaxExrAttributeBytes = int64_t{1} << 20;
// Lossless compressions the reader accepts, with the scanlines per chunk and the most pixel
// bytes one byte of chunk data can expand to (deflate is bounded by 1032:1, RLE by 64:1).
struct ExrCompression {
  const char* name;
  int lines_per_chunk;
  uint64_t max_expansion;
};
constexpr ExrCompression kExrCompressions[] = {
    {"NONE", 1, 1}, {"RLE", 1, 64}, {"ZIPS", 1, 1032}, {"ZIP", 16, 1032}};

// OpenEXR 3.1 reads an attribute of a type it knows by that type's own layout, whatever size the
// file declares (a float declared as 68 bytes is read as 4, and the next attribute is then read
// from the middle of this one). So a known fixed-size type must declare exactly its size.
// Variable-size types whose values hold their own lengths (OpenEXR allocates those unchecked)
// are refused; unknown types are read as opaque bytes of the declared size, bounded above.
int64_t ExrFixedSize(const std::string& type) {
  static const std::pair<const char*, int64_t> kSizes[] = {{"box2i", 16},
                                                           {"box2f", 16},
                                                           {"chromaticities", 32},
                                                           {"compression", 1},
                                                           {"deepImageState", 1},
                                                           {"double", 8},
                                                           {"envmap", 1},
                                                           {"float", 4},
                                                           {"int", 4},
                                                           {"keycode", 28},
                                                           {"lineOrder", 1},
                                                           {"m33f", 36},
                                                           {"m33d", 72},
                                                           {"m44f", 64},
                                                           {"m44d", 128},
                                                           {"rational", 8},
                                                           {"tiledesc", 9},
                                                           {"timecode", 8},
                                                           {"v2i", 8},
                                                           {"v2f", 8},
                                                           {"v2d", 16},
                                                           {"v3i", 12},
                                                           {"v3f", 12},
                                                           {"v3d", 24}};
  for (const auto& [name, size] : kSizes) {
    if (type == name) return size;
  }
  return -1;
}
bool ExrRefusedType(const std::string& type) {
  return type == "preview" || type == "stringvector" || type == "idmanifest";
}

std::string ExrName(ByteReader& r, uint32_t max_length, const char* what) {
  std::string name;
  while (true) {
    const char c = static_cast<char>(r.U8(what));
    if (c == '\0') return name;
    if (name.size() == max_length) {
      r.Fail(std::string(what) + " is longer than " + std::to_string(max_length) +
             " characters (no NUL)");
    }
    name.push_back(c);
  }
}

// Checks the header of an EXR float layer in `bytes` (a single-part scanline image with one FLOAT
// channel, lossless compression, a data window within the grid limits, an offset table and enough
// chunk data for the declared pixels); throws Error naming `path` and the byte offset.
void CheckLayerExrHeader(const std::vector<uint8_t>& bytes, const fs::path& path) {
  ByteReader r(bytes.data(), bytes.size(), path);
  uint8_t magic[4];
  r.Bytes(magic, 4, "the OpenEXR magic 76 2f 31 01");
  if (std::memcmp(magic, kExrMagic, 4) != 0) {
    throw ErrorAtOffset(path, 0, "not a readable OpenEXR layer: expected the magic 76 2f 31 01");
  }
  const uint32_t version = r.U32("the OpenEXR version field");
  if ((version & 0xff) != 2) {
    throw ErrorAtOffset(path, 4,
                        "OpenEXR file version " + std::to_string(version & 0xff) +
                            " is not supported (this build reads 2)");
  }
  if ((version & ~uint32_t{0xff | kExrLongNames}) != 0) {
    throw ErrorAtOffset(
        path, 4, "expected a single-part scanline OpenEXR image (flags 0x" + [&] {
          char hex[16];
          std::snprintf(hex, sizeof hex, "%x", version & ~0xffu);
          return std::string(hex);
        }() + " mark a tiled, deep or multi-part file)");
  }
  const uint32_t max_name = (version & kExrLongNames) ? 255 : 31;
  std::set<std::string> seen;
  int64_t width = 0, height = 0;
  const ExrCompression* compression = nullptr;
  bool have_channels = false;
  while (true) {
    const uint64_t at = r.offset();
    const std::string name = ExrName(r, max_name, "an attribute name");
    if (name.empty()) break;
    const std::string type = ExrName(r, max_name, "an attribute type name");
    if (type.empty()) throw ErrorAtOffset(path, at, "attribute '" + name + "' has no type");
    const uint64_t size_at = r.offset();
    const int64_t size = r.I32("an attribute size");
    if (size < 0 || size > kMaxExrAttributeBytes || static_cast<uint64_t>(size) > r.remaining()) {
      throw ErrorAtOffset(path, size_at,
                          "attribute '" + name + "' declares " + std::to_string(size) + " bytes; " +
                              std::to_string(r.remaining()) +
                              " bytes are left in the file (at most " +
                              std::to_string(kMaxExrAttributeBytes) + " accepted)");
    }
    if (!seen.insert(name).second) {
      throw ErrorAtOffset(path, at, "attribute '" + name + "' appears twice");
    }
    if (const int64_t fixed = ExrFixedSize(type); fixed >= 0 && size != fixed) {
      throw ErrorAtOffset(path, size_at,
                          "attribute '" + name + "' of type " + type + " declares " +
                              std::to_string(size) + " bytes; the type has " +
                              std::to_string(fixed));
    }
    if (ExrRefusedType(type)) {
      throw ErrorAtOffset(path, at,
                          "attribute '" + name + "' has type " + type +
                              ", which strata layers do not use (refused: OpenEXR would "
                              "allocate the sizes inside it unchecked)");
    }
    const uint64_t value_at = r.offset();
    ByteReader value(bytes.data() + value_at, static_cast<size_t>(size), path, value_at);
    auto expect_type = [&](const char* expected, int64_t expected_size) {
      if (type != expected || (expected_size >= 0 && size != expected_size)) {
        throw ErrorAtOffset(path, at,
                            "attribute '" + name + "' must be a " + expected + " of " +
                                std::to_string(expected_size) + " bytes, found " + type + " of " +
                                std::to_string(size));
      }
    };
    if (name == "dataWindow") {
      expect_type("box2i", 16);
      const int64_t x_min = value.I32("dataWindow x min"), y_min = value.I32("dataWindow y min");
      const int64_t x_max = value.I32("dataWindow x max"), y_max = value.I32("dataWindow y max");
      width = x_max - x_min + 1;
      height = y_max - y_min + 1;
      if (width <= 0 || height <= 0 || width > kMaxSide || height > kMaxSide ||
          width * height > kMaxCells) {
        throw ErrorAtOffset(path, value_at,
                            "data window " + std::to_string(width) + " x " +
                                std::to_string(height) + " is outside 1.." +
                                std::to_string(kMaxSide) + " per side");
      }
    } else if (name == "compression") {
      expect_type("compression", 1);
      const uint8_t c = value.U8("compression");
      if (c >= std::size(kExrCompressions)) {
        throw ErrorAtOffset(path, value_at,
                            "compression " + std::to_string(c) +
                                " is not supported (this build reads NONE, RLE, ZIPS and ZIP)");
      }
      compression = &kExrCompressions[c];
    } else if (name == "channels") {
      expect_type("chlist", -1);
      const std::string channel = ExrName(value, max_name, "a channel name");
      if (channel.empty()) throw ErrorAtOffset(path, value_at, "expected one channel, found none");
      const uint64_t type_at = value.offset();
      if (value.I32("the channel's pixel type") != 2) {
        throw ErrorAtOffset(path, type_at, "channel '" + channel + "' must be FLOAT (type 2)");
      }
      value.Skip(4, "the channel's linear flag and reserved bytes");
      const uint64_t sampling_at = value.offset();
      if (value.I32("the channel's x sampling") != 1 ||
          value.I32("the channel's y sampling") != 1) {
        throw ErrorAtOffset(path, sampling_at, "channel '" + channel + "' must not be subsampled");
      }
      const uint64_t end_at = value.offset();
      if (value.U8("the end of the channel list") != 0 || value.remaining() != 0) {
        throw ErrorAtOffset(path, end_at, "expected exactly one channel");
      }
      have_channels = true;
    }
    r.Skip(static_cast<size_t>(size), "the attribute value");
  }
  if (!have_channels) throw ErrorInFile(path, "missing OpenEXR attribute 'channels'");
  if (width == 0) throw ErrorInFile(path, "missing OpenEXR attribute 'dataWindow'");
  if (compression == nullptr) throw ErrorInFile(path, "missing OpenEXR attribute 'compression'");
  const uint64_t chunks = (static_cast<uint64_t>(height) + compression->lines_per_chunk - 1) /
                          compression->lines_per_chunk;
  const uint64_t table_at = r.offset();
  if (chunks * 8 > r.remaining()) {
    throw ErrorAtOffset(path, table_at,
                        "truncated: the offset table of " + std::to_string(chunks) +
                            " chunks needs " + std::to_string(chunks * 8) + " bytes, " +
                            std::to_string(r.remaining()) + " left");
  }
  // Each chunk has an 8-byte header (scanline, size) and expands to at most max_expansion times
  // its data: a file too small for its declared pixels is refused before they are allocated.
  const uint64_t data = r.remaining() - chunks * 8;
  const uint64_t pixel_bytes = static_cast<uint64_t>(width) * height * sizeof(float);
  if (data < chunks * 8 || (data - chunks * 8) * compression->max_expansion < pixel_bytes) {
    throw ErrorAtOffset(path, table_at + chunks * 8,
                        "truncated: " + std::to_string(data) + " bytes of " + compression->name +
                            " chunks cannot hold " + std::to_string(width) + " x " +
                            std::to_string(height) + " FLOAT pixels");
  }
}

// The checked bytes, handed to OpenEXR without reopening the file.
class MemoryIStream : public Imf::IStream {
 public:
  MemoryIStream(const std::vector<uint8_t>& bytes, const fs::path& path)
      : Imf::IStream(path.c_str()), bytes_(bytes) {}
  bool read(char c[], int n) override {
    if (n < 0 || static_cast<uint64_t>(n) > bytes_.size() - pos_) {
      throw Error(std::string(fileName()) + ": offset " + std::to_string(pos_) +
                  ": truncated OpenEXR data");
    }
    std::memcpy(c, bytes_.data() + pos_, static_cast<size_t>(n));
    pos_ += static_cast<uint64_t>(n);
    return pos_ < bytes_.size();
  }
  uint64_t tellg() override { return pos_; }
  void seekg(uint64_t pos) override { pos_ = std::min<uint64_t>(pos, bytes_.size()); }

 private:
  const std::vector<uint8_t>& bytes_;
  uint64_t pos_ = 0;
};

}  // namespace

FloatLayer ReadLayerExr(const fs::path& path) {
  FloatLayer layer;
  const std::vector<uint8_t> bytes =
      ReadFileBytes(path, uint64_t{kMaxCells} * sizeof(float) + (uint64_t{1} << 26));
  CheckLayerExrHeader(bytes, path);
  try {
    MemoryIStream stream(bytes, path);
    Imf::InputFile file(stream, /*numThreads=*/0);
    const Imf::Header& h = file.header();
    const auto* format = h.findTypedAttribute<Imf::StringAttribute>("strata.format");
    const auto* version = h.findTypedAttribute<Imf::IntAttribute>("strata.version");
    if (format == nullptr || format->value() != kLayerFormat) {
      throw ErrorInFile(path, std::string("expected attribute strata.format = ") + kLayerFormat);
    }
    if (version == nullptr || version->value() != kVersion) {
      throw ErrorInFile(
          path, "unsupported strata.version (this build reads " + std::to_string(kVersion) + ")");
    }
    auto number = [&](const char* key) {
      const auto* a = h.findTypedAttribute<Imf::DoubleAttribute>(key);
      if (a == nullptr) throw ErrorInFile(path, std::string("missing attribute ") + key);
      return a->value();
    };
    const Imath::Box2i dw = h.dataWindow();
    GridGeometry& g = layer.geometry;
    g.width = dw.max.x - dw.min.x + 1;
    g.height = dw.max.y - dw.min.y + 1;
    g.resolution_m = number("strata.resolution_m");
    g.origin_m = {number("strata.origin_x_m"), number("strata.origin_y_m")};
    CheckGeometry(g, path);
    auto it = h.channels().begin();
    if (it == h.channels().end()) throw ErrorInFile(path, "no channel");
    layer.channel = it.name();
    std::vector<float> top_down(static_cast<size_t>(g.width) * g.height);
    Imf::FrameBuffer fb;
    char* base = reinterpret_cast<char*>(top_down.data()) -
                 (static_cast<ptrdiff_t>(dw.min.x) + static_cast<ptrdiff_t>(dw.min.y) * g.width) *
                     static_cast<ptrdiff_t>(sizeof(float));
    fb.insert(layer.channel, Imf::Slice(Imf::FLOAT, base, sizeof(float), sizeof(float) * g.width));
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
    layer.values.resize(top_down.size());
    for (int row = 0; row < g.height; ++row) {
      std::copy_n(top_down.begin() + static_cast<size_t>(g.height - 1 - row) * g.width, g.width,
                  layer.values.begin() + static_cast<size_t>(row) * g.width);
    }
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw ErrorInFile(path, std::string("not a readable OpenEXR layer: ") + e.what());
  }
  return layer;
}

}  // namespace strata::grid
