#include "stages/import/spill.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>

#include "common/error.h"

namespace strata::import {
namespace {

constexpr size_t kBufferBytes = 1 << 16;

std::string SpillError(const std::string& what) {
  return "temporary spill file: " + what + ": " + std::strerror(errno);
}

}  // namespace

RecordSpill::RecordSpill(size_t record_bytes) : record_bytes_(record_bytes) {
  if (record_bytes_ == 0) return;
  std::string name = (std::filesystem::temp_directory_path() / "strata-spill-XXXXXX").string();
  fd_ = ::mkstemp(name.data());
  if (fd_ < 0) throw Error(SpillError("cannot create " + name));
  ::unlink(name.c_str());
  buffer_.reserve(std::max(kBufferBytes, record_bytes_));
}

RecordSpill::~RecordSpill() {
  if (fd_ >= 0) ::close(fd_);
}

void RecordSpill::Flush() {
  size_t done = 0;
  while (done < buffer_.size()) {
    const ssize_t n = ::pwrite(fd_, buffer_.data() + done, buffer_.size() - done,
                               static_cast<off_t>(flushed_ * record_bytes_ + done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw Error(SpillError("write failed (disk full?)"));
    done += static_cast<size_t>(n);
  }
  flushed_ = count_;
  buffer_.clear();
}

void RecordSpill::Append(const void* record) {
  ++count_;
  if (record_bytes_ == 0) return;
  const char* r = static_cast<const char*>(record);
  buffer_.insert(buffer_.end(), r, r + record_bytes_);
  if (buffer_.size() >= kBufferBytes) Flush();
}

void RecordSpill::ReadBlock(uint64_t first, uint64_t n, char* out) {
  size_t done = 0;
  while (done < n * record_bytes_) {
    const ssize_t got = ::pread(fd_, out + done, n * record_bytes_ - done,
                                static_cast<off_t>(first * record_bytes_ + done));
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) throw Error(SpillError("read failed"));
    done += static_cast<size_t>(got);
  }
}

void RecordSpill::Read(uint64_t index, void* record) {
  if (index >= count_) {
    throw Error("RecordSpill: record " + std::to_string(index) + " of " + std::to_string(count_));
  }
  if (record_bytes_ == 0) return;
  if (index >= flushed_) {
    std::memcpy(record, buffer_.data() + (index - flushed_) * record_bytes_, record_bytes_);
    return;
  }
  // Records are mostly read in the order they were written: read a block ahead.
  if (index < cache_first_ || index >= cache_first_ + cache_count_) {
    const uint64_t per_block = std::max<uint64_t>(1, kBufferBytes / record_bytes_);
    cache_count_ = std::min(per_block, flushed_ - index);
    cache_.resize(cache_count_ * record_bytes_);
    ReadBlock(index, cache_count_, cache_.data());
    cache_first_ = index;
  }
  std::memcpy(record, cache_.data() + (index - cache_first_) * record_bytes_, record_bytes_);
}

void RecordSpill::ForEach(const std::function<void(const void* record)>& f) {
  if (record_bytes_ == 0) {
    for (uint64_t i = 0; i < count_; ++i) f(nullptr);
    return;
  }
  Flush();
  const uint64_t per_block = std::max<uint64_t>(1, kBufferBytes / record_bytes_);
  std::vector<char> block(per_block * record_bytes_);
  for (uint64_t first = 0; first < count_; first += per_block) {
    const uint64_t n = std::min(per_block, count_ - first);
    ReadBlock(first, n, block.data());
    for (uint64_t i = 0; i < n; ++i) f(block.data() + i * record_bytes_);
  }
}

}  // namespace strata::import
