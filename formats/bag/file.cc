#include "formats/bag/file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "common/error.h"

namespace strata::bag::detail {

RandomFile::RandomFile(const std::filesystem::path& path) : path_(path), name_(path.string()) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw ErrorInFile(path, std::string("cannot open: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd_);
    throw ErrorInFile(path, "not a regular file");
  }
  size_ = static_cast<uint64_t>(st.st_size);
}

RandomFile::RandomFile(std::shared_ptr<const std::vector<uint8_t>> bytes,
                       const std::filesystem::path& path)
    : path_(path), name_(path.string()), bytes_(std::move(bytes)), size_(bytes_->size()) {}

RandomFile::~RandomFile() {
  if (fd_ >= 0) ::close(fd_);
}

void RandomFile::Read(uint64_t offset, uint64_t n, std::vector<uint8_t>* out,
                      const char* what) const {
  if (offset > size_ || n > size_ - offset) {
    // Checked before resizing, so a lying length never allocates.
    Read(offset, n, static_cast<uint8_t*>(nullptr), what);
  }
  out->resize(n);
  Read(offset, n, out->data(), what);
}

void RandomFile::Read(uint64_t offset, uint64_t n, uint8_t* out, const char* what) const {
  if (offset > size_ || n > size_ - offset) {
    const uint64_t have = offset > size_ ? 0 : size_ - offset;
    throw ErrorAtOffset(path_, offset,
                        "the file ends after " + std::to_string(have) + " of the " +
                            std::to_string(n) + " bytes of " + what + " (truncated?)");
  }
  if (bytes_) {
    if (n > 0) std::memcpy(out, bytes_->data() + offset, n);
    return;
  }
  uint64_t done = 0;
  while (done < n) {
    const ssize_t got = ::pread(fd_, out + done, n - done, static_cast<off_t>(offset + done));
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) {
      throw ErrorAtOffset(path_, offset + done,
                          std::string("read failed: ") + (got < 0 ? std::strerror(errno) : "EOF"));
    }
    done += static_cast<uint64_t>(got);
  }
}

}  // namespace strata::bag::detail
