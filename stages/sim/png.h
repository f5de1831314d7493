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

// PNG bytes of a 16-bit depth frame (grayscale, big-endian samples), every row SUB-filtered and
// the whole image deflated by libdeflate at level 1: a ward frame 0.61 -> 0.14 MB in about 2 ms,
// where libpng's SUB filter with zlib's Huffman-only coding (OpenCV's fastest) gives 0.19 MB in
// 4. libpng compresses through zlib only, so the PNG chunks are written here.
std::vector<uint8_t> EncodeDepthPng(const cv::Mat& depth, const std::filesystem::path& name);

// PNG bytes of an object face: libpng's SUB filter and Huffman-only deflate through OpenCV.
std::vector<uint8_t> EncodePng(const cv::Mat& image, const std::filesystem::path& name);

}  // namespace strata::sim
