#include "stages/sim/png.h"

#include <libdeflate.h>
#include <png.h>

#include <memory>

#include <opencv2/imgcodecs.hpp>

#include "common/error.h"

namespace strata::sim {

std::vector<uint8_t> EncodePng(const cv::Mat& image, const std::filesystem::path& name) {
  std::vector<uint8_t> bytes;
  // No compression level given: OpenCV then sets libpng's SUB filter and zlib's fastest level
  // (with a level, libpng tries all five filters on every row, twice the time for 7 % less).
  if (!cv::imencode(".png", image, bytes,
                    {cv::IMWRITE_PNG_STRATEGY, cv::IMWRITE_PNG_STRATEGY_HUFFMAN_ONLY})) {
    throw ErrorInFile(name, "PNG encoding failed");
  }
  return bytes;
}

namespace {

void Append(png_structp png, png_bytep data, png_size_t size) {
  auto* out = static_cast<std::vector<uint8_t>*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + size);
}

void NoFlush(png_structp) {}

void PutU32(std::vector<uint8_t>* out, uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out->push_back(static_cast<uint8_t>(v >> shift));
}

// Appends a PNG chunk: length, type, data, CRC-32 of type and data (PNG spec, section 5.3).
void PutChunk(std::vector<uint8_t>* out, const char type[4], const uint8_t* data, size_t size) {
  PutU32(out, static_cast<uint32_t>(size));
  const size_t type_at = out->size();
  out->insert(out->end(), type, type + 4);
  out->insert(out->end(), data, data + size);
  PutU32(out,
         static_cast<uint32_t>(libdeflate_crc32(0, out->data() + type_at, out->size() - type_at)));
}

}  // namespace

std::vector<uint8_t> EncodeDepthPng(const cv::Mat& depth, const std::filesystem::path& name) {
  if (depth.type() != CV_16UC1 || depth.empty()) {
    throw ErrorInFile(name, "not a 16-bit single-channel image");
  }
  // Filtered scanlines: filter type 1 (SUB) then each byte less the byte 2 before it (one
  // sample); the first sample's bytes stand alone.
  const size_t row_bytes = 2 * static_cast<size_t>(depth.cols);
  std::vector<uint8_t> filtered(static_cast<size_t>(depth.rows) * (row_bytes + 1));
  uint8_t* f = filtered.data();
  for (int r = 0; r < depth.rows; ++r) {
    const uint16_t* row = depth.ptr<uint16_t>(r);
    *f++ = 1;
    uint8_t prev_hi = 0, prev_lo = 0;
    for (int c = 0; c < depth.cols; ++c) {
      const uint8_t hi = static_cast<uint8_t>(row[c] >> 8), lo = static_cast<uint8_t>(row[c]);
      *f++ = static_cast<uint8_t>(hi - prev_hi);
      *f++ = static_cast<uint8_t>(lo - prev_lo);
      prev_hi = hi, prev_lo = lo;
    }
  }
  const std::unique_ptr<libdeflate_compressor, void (*)(libdeflate_compressor*)> compressor(
      libdeflate_alloc_compressor(1), libdeflate_free_compressor);
  if (compressor == nullptr) throw ErrorInFile(name, "PNG encoding failed (libdeflate)");
  std::vector<uint8_t> zlib(libdeflate_zlib_compress_bound(compressor.get(), filtered.size()));
  const size_t zlib_size = libdeflate_zlib_compress(compressor.get(), filtered.data(),
                                                    filtered.size(), zlib.data(), zlib.size());
  if (zlib_size == 0) throw ErrorInFile(name, "PNG encoding failed (libdeflate)");

  std::vector<uint8_t> bytes = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  bytes.reserve(zlib_size + 64);
  std::vector<uint8_t> ihdr;
  PutU32(&ihdr, static_cast<uint32_t>(depth.cols));
  PutU32(&ihdr, static_cast<uint32_t>(depth.rows));
  // Bit depth 16, colour type 0 (grayscale), deflate, adaptive filtering, no interlace.
  ihdr.insert(ihdr.end(), {16, 0, 0, 0, 0});
  PutChunk(&bytes, "IHDR", ihdr.data(), ihdr.size());
  PutChunk(&bytes, "IDAT", zlib.data(), zlib_size);
  PutChunk(&bytes, "IEND", nullptr, 0);
  return bytes;
}

std::vector<uint8_t> EncodeStoredColorPng(const cv::Mat& bgr, const std::filesystem::path& name) {
  if (bgr.type() != CV_8UC3 || bgr.empty()) throw ErrorInFile(name, "not an 8-bit BGR image");
  std::vector<uint8_t> bytes;
  // Level 0 adds 5 bytes per 64 KiB stored block, 12 per IDAT chunk and 57 around them.
  const size_t raw = static_cast<size_t>(bgr.rows) * (3 * static_cast<size_t>(bgr.cols) + 1);
  bytes.reserve(raw + raw / 8192 + 1024);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png != nullptr ? png_create_info_struct(png) : nullptr;
  // libpng reports an error by a longjmp back here (no C++ object is made after this point).
  if (info == nullptr || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw ErrorInFile(name, "PNG encoding failed (libpng)");
  }
  png_set_write_fn(png, &bytes, Append, NoFlush);
  png_set_IHDR(png, info, bgr.cols, bgr.rows, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_NONE);
  png_set_compression_level(png, 0);
  png_set_compression_buffer_size(png, 1 << 20);  // one IDAT chunk per MiB
  png_write_info(png, info);
  png_set_bgr(png);
  for (int r = 0; r < bgr.rows; ++r) png_write_row(png, const_cast<png_bytep>(bgr.ptr<uint8_t>(r)));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return bytes;
}

}  // namespace strata::sim
