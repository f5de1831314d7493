#pragma once
// Chunk and message decompression through Debian's libbz2, liblz4 (frame format) and libzstd.
// The output grows as the stream decodes, never beyond `expected_size`, so a size field that lies
// costs no more memory than the data really holds; a stream that ends short of it, or would run
// past it, is an error naming the file and the record's offset.
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace strata::bag::detail {

enum class Codec { kNone, kBz2, kLz4, kZstd };

// Decompresses `in` (a whole bz2 stream, LZ4 frame or zstd frame sequence) into `out`, which ends
// up exactly `expected_size` bytes; `what` names the record ("chunk") in errors at `offset`.
void Decompress(Codec codec, std::span<const uint8_t> in, uint64_t expected_size,
                std::vector<uint8_t>* out, const std::filesystem::path& file, uint64_t offset,
                const std::string& what);

// A zstd frame sequence of unknown decompressed size (rosbag2 per-message compression), at most
// `max_size` bytes.
void DecompressZstdUnknownSize(std::span<const uint8_t> in, uint64_t max_size,
                               std::vector<uint8_t>* out, const std::filesystem::path& file,
                               uint64_t offset, const std::string& what);

}  // namespace strata::bag::detail
