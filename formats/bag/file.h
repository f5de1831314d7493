#pragma once
// Random access to a container file with bounded reads: every read names the byte offset and what
// was expected there when the file ends first, so truncation is a clear error.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace strata::bag::detail {

class RandomFile {
 public:
  explicit RandomFile(const std::filesystem::path& path);
  // Bytes in memory under the name `path` (fuzz targets, tests).
  RandomFile(std::shared_ptr<const std::vector<uint8_t>> bytes, const std::filesystem::path& path);
  ~RandomFile();
  RandomFile(const RandomFile&) = delete;
  RandomFile& operator=(const RandomFile&) = delete;

  const std::filesystem::path& path() const { return path_; }
  const std::string& name() const { return name_; }
  uint64_t size() const { return size_; }
  // Reads exactly `n` bytes at `offset` into `out` (resized); throws "FILE: offset N: the file ends
  // after M of the n bytes of <what>" when it is shorter.
  void Read(uint64_t offset, uint64_t n, std::vector<uint8_t>* out, const char* what) const;
  void Read(uint64_t offset, uint64_t n, uint8_t* out, const char* what) const;

 private:
  std::filesystem::path path_;
  std::string name_;
  int fd_ = -1;
  std::shared_ptr<const std::vector<uint8_t>> bytes_;
  uint64_t size_ = 0;
};

// Little-endian loads from a buffer the caller has bounds-checked.
inline uint32_t LoadU32(const uint8_t* p) {
  return uint32_t{p[0]} | uint32_t{p[1]} << 8 | uint32_t{p[2]} << 16 | uint32_t{p[3]} << 24;
}
inline uint64_t LoadU64(const uint8_t* p) {
  return uint64_t{LoadU32(p)} | uint64_t{LoadU32(p + 4)} << 32;
}
inline uint16_t LoadU16(const uint8_t* p) { return static_cast<uint16_t>(p[0] | p[1] << 8); }

}  // namespace strata::bag::detail
