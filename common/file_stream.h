#pragma once
// A file written as a stream, for outputs too large to build in memory first, with
// WriteFileAtomic's guarantees (common/file_io.h): the bytes go to a temporary file beside `path`,
// named as WriteFileAtomic names its own (so RemoveStaleTemporaries knows it); Commit() flushes,
// fsyncs and renames it over `path`. Destroyed without Commit(), the temporary is removed.
// Implemented in file_io.cc, beside the atomic writes whose naming it shares.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <ostream>

namespace strata {

class AtomicFileStream {
 public:
  explicit AtomicFileStream(std::filesystem::path path);
  ~AtomicFileStream();
  AtomicFileStream(const AtomicFileStream&) = delete;
  AtomicFileStream& operator=(const AtomicFileStream&) = delete;
  std::ostream& out() { return out_; }
  // Overwrites `size` bytes at `offset` (a header whose fields are known only at the end).
  void Patch(uint64_t offset, const void* data, size_t size);
  void Commit();

 private:
  std::filesystem::path path_, temp_;
  std::ofstream out_;
  bool committed_ = false;
};

}  // namespace strata
