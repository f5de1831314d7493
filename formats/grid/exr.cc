// Float layers as OpenEXR (one FLOAT channel, ZIP compression, the strata attributes).
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfDoubleAttribute.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStringAttribute.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <set>

#include "common/binary.h"
#include "common/error.h"
#include "common/file_io.h"
#include "formats/grid/grid.h"

namespace strata::grid {
namespace fs = std::filesystem;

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
