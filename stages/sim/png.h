#pragma once
// The simulator's PNG writers for its sensor images and object faces.
#include <cstdint>
#include <filesystem>
#include <vector>

#include <opencv2/core.hpp>

namespace strata::sim {

// PNG bytes of a noisy 8-bit BGR colour frame, stored without compression (zlib level 0, no row
// filter) through libpng. The sensor noise leaves little to compress: Huffman coding saved 30 %
// of a ward frame (0.92 -> 0.65 MB) for 7-8 ms of its 41 ms, where storing takes about 1 ms, and
// readers then inflate a copy. OpenCV's encoder cannot store without trying every row filter.
std::vector<uint8_t> EncodeStoredColorPng(const cv::Mat& bgr, const std::filesystem::path& name);

// PNG bytes of a depth image or an object face: libpng's SUB filter and Huffman-only deflate
// through OpenCV (16-bit depth compresses about 3x that way: 0.61 -> 0.19 MB, 4 ms).
std::vector<uint8_t> EncodePng(const cv::Mat& image, const std::filesystem::path& name);

}  // namespace strata::sim
