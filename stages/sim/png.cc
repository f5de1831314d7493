#include "stages/sim/png.h"

#include <png.h>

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

}  // namespace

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
