#pragma once
// Fixed-size records kept in an unlinked temporary file instead of memory: the bag import's
// streams (scans, odometry, TF samples) are appended in file order and read back in stamp
// order, so the import's memory does not grow with the bag. The file disappears with the object
// (or the process).
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

namespace strata::import {

class RecordSpill {
 public:
  // `record_bytes` may be 0 (records that hold nothing are only counted).
  explicit RecordSpill(size_t record_bytes);
  ~RecordSpill();
  RecordSpill(const RecordSpill&) = delete;
  RecordSpill& operator=(const RecordSpill&) = delete;

  size_t record_bytes() const { return record_bytes_; }
  uint64_t size() const { return count_; }
  void Append(const void* record);
  // Copies record `index` (< size()) into `record`.
  void Read(uint64_t index, void* record);
  // Every record in order, read in blocks.
  void ForEach(const std::function<void(const void* record)>& f);

 private:
  void Flush();
  void ReadBlock(uint64_t first, uint64_t n, char* out);
  size_t record_bytes_;
  int fd_ = -1;
  uint64_t count_ = 0, flushed_ = 0;  // records appended, records in the file
  std::vector<char> buffer_;          // records after `flushed_`
  std::vector<char> cache_;           // records read ahead, from cache_first_
  uint64_t cache_first_ = 0, cache_count_ = 0;
};

}  // namespace strata::import
