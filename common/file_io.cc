#include "common/file_io.h"

#include <fcntl.h>
#include <openssl/evp.h>
#include <signal.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>

#include "common/error.h"
#include "common/file_stream.h"

namespace strata {
namespace fs = std::filesystem;

namespace {

std::string ErrnoText() { return std::strerror(errno); }

std::string HexOf(const unsigned char* digest, unsigned int length) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex;
  hex.reserve(2 * length);
  for (unsigned int i = 0; i < length; ++i) {
    hex.push_back(kHex[digest[i] >> 4]);
    hex.push_back(kHex[digest[i] & 15]);
  }
  return hex;
}

// A name beside `path` that no other writer (thread or process) uses at the same time.
fs::path TemporaryNameFor(const fs::path& path) {
  static std::atomic<uint64_t> counter{0};
  fs::path temp = path;
  temp += ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
  // Keep the real extension last: some libraries pick the encoder from it (OpenCV, OpenEXR).
  temp += path.extension();
  return temp;
}

void FsyncFile(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) throw ErrorInFile(path, "cannot reopen to flush: " + ErrnoText());
  const int rc = ::fsync(fd);
  ::close(fd);
  if (rc != 0) throw ErrorInFile(path, "cannot flush to disk: " + ErrnoText());
}

void CommitTemporary(const fs::path& temp, const fs::path& path) {
  FsyncFile(temp);
  std::error_code ec;
  fs::rename(temp, path, ec);
  if (ec) throw ErrorInFile(path, "cannot rename temporary file into place: " + ec.message());
}

}  // namespace

std::vector<uint8_t> ReadFileBytes(const fs::path& path, uint64_t max_bytes) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw ErrorInFile(path, "no such file");
  const uint64_t size = fs::file_size(path, ec);
  if (ec) throw ErrorInFile(path, "cannot read size: " + ec.message());
  if (size > max_bytes) {
    throw ErrorInFile(path, "file is " + std::to_string(size) + " bytes, more than the " +
                                std::to_string(max_bytes) + " allowed");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ErrorInFile(path, "cannot open: " + ErrnoText());
  std::vector<uint8_t> bytes(size);
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size));
  if (static_cast<uint64_t>(in.gcount()) != size) throw ErrorInFile(path, "short read");
  return bytes;
}

std::string ReadFileText(const fs::path& path, uint64_t max_bytes) {
  const std::vector<uint8_t> bytes = ReadFileBytes(path, max_bytes);
  return std::string(bytes.begin(), bytes.end());
}

void WriteFileAtomic(const fs::path& path, const std::function<void(std::ostream&)>& write) {
  WriteFileAtomicVia(path, [&](const fs::path& temp) {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    if (!out) throw ErrorInFile(path, "cannot create file: " + ErrnoText());
    write(out);
    out.flush();
    if (!out) throw ErrorInFile(path, "write failed (disk full?)");
    out.close();
    if (!out) throw ErrorInFile(path, "close failed (disk full?)");
  });
}

void WriteFileAtomic(const fs::path& path, std::string_view bytes) {
  WriteFileAtomic(path, [&](std::ostream& out) {
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  });
}

void WriteFileAtomicVia(const fs::path& path,
                        const std::function<void(const fs::path& temp)>& write) {
  const fs::path temp = TemporaryNameFor(path);
  try {
    write(temp);
    std::error_code ec;
    if (!fs::is_regular_file(temp, ec)) throw ErrorInFile(path, "writer produced no file");
    CommitTemporary(temp, path);
  } catch (...) {
    std::error_code ignored;
    fs::remove(temp, ignored);
    throw;
  }
}

AtomicFileStream::AtomicFileStream(fs::path path)
    : path_(std::move(path)), temp_(TemporaryNameFor(path_)) {
  out_.open(temp_, std::ios::binary | std::ios::trunc);
  if (!out_) throw ErrorInFile(path_, "cannot create file: " + ErrnoText());
}

AtomicFileStream::~AtomicFileStream() {
  if (committed_) return;
  out_.close();
  std::error_code ignored;
  fs::remove(temp_, ignored);
}

void AtomicFileStream::Patch(uint64_t offset, const void* data, size_t size) {
  out_.seekp(static_cast<std::streamoff>(offset));
  out_.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
  out_.seekp(0, std::ios::end);
  if (!out_) throw ErrorInFile(path_, "write failed (disk full?)");
}

void AtomicFileStream::Commit() {
  if (committed_) throw Error("AtomicFileStream: " + path_.string() + " committed twice");
  out_.flush();
  if (!out_) throw ErrorInFile(path_, "write failed (disk full?)");
  out_.close();
  if (!out_) throw ErrorInFile(path_, "close failed (disk full?)");
  CommitTemporary(temp_, path_);
  committed_ = true;
}

bool IsAtomicTemporaryName(const std::string& name, long long* pid) {
  // NAME + ".tmp." + PID + "." + N + extension(NAME), as TemporaryNameFor makes it.
  auto digits = [](std::string_view s) {
    return !s.empty() && s.size() <= 18 && s.find_first_not_of("0123456789") == std::string::npos;
  };
  for (size_t at = name.find(".tmp."); at != std::string::npos; at = name.find(".tmp.", at + 1)) {
    if (at == 0) continue;
    const std::string stem = name.substr(0, at);
    const std::string ext = fs::path(stem).extension().string();
    std::string_view rest = std::string_view(name).substr(at + 5);
    if (rest.size() < ext.size() || rest.substr(rest.size() - ext.size()) != ext) continue;
    rest.remove_suffix(ext.size());
    const size_t dot = rest.find('.');
    if (dot == std::string_view::npos) continue;
    const std::string_view pid_text = rest.substr(0, dot), counter = rest.substr(dot + 1);
    if (!digits(pid_text) || !digits(counter)) continue;
    *pid = std::stoll(std::string(pid_text));
    return true;
  }
  return false;
}

std::vector<fs::path> RemoveStaleTemporaries(const fs::path& dir) {
  std::vector<fs::path> removed;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return removed;
  std::vector<fs::path> stale;
  for (auto it =
           fs::recursive_directory_iterator(dir, fs::directory_options::skip_permission_denied, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (!it->is_regular_file(ec) || it->is_symlink(ec)) continue;
    long long pid = 0;
    if (!IsAtomicTemporaryName(it->path().filename().string(), &pid)) continue;
    // A running process (ESRCH means none; EPERM means it exists under another user).
    if (pid == ::getpid()) continue;
    if (pid > 0 && pid <= INT32_MAX && (::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM))
      continue;
    stale.push_back(it->path());
  }
  for (const fs::path& p : stale) {
    if (fs::remove(p, ec)) removed.push_back(p);
  }
  return removed;
}

void EnsureWritableDirectory(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw ErrorInFile(dir, "cannot create output folder: " + ec.message());
  if (!fs::is_directory(dir, ec)) throw ErrorInFile(dir, "is not a folder");
  if (::access(dir.c_str(), W_OK) != 0) throw ErrorInFile(dir, "output folder is not writable");
}

std::string Sha256Hex(std::string_view bytes) {
  std::array<unsigned char, EVP_MAX_MD_SIZE> digest{};
  unsigned int length = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), digest.data(), &length, EVP_sha256(), nullptr) != 1) {
    throw Error("SHA-256 failed");
  }
  return HexOf(digest.data(), length);
}

std::string Sha256OfFile(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw ErrorInFile(path, "no such file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ErrorInFile(path, "cannot open to hash");
  std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx(EVP_MD_CTX_new(), EVP_MD_CTX_free);
  EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr);
  std::vector<char> buffer(1 << 20);
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    EVP_DigestUpdate(ctx.get(), buffer.data(), static_cast<size_t>(in.gcount()));
  }
  std::array<unsigned char, EVP_MAX_MD_SIZE> digest{};
  unsigned int length = 0;
  EVP_DigestFinal_ex(ctx.get(), digest.data(), &length);
  return HexOf(digest.data(), length);
}

fs::path ResolveInside(const fs::path& base, const std::string& relative,
                       const fs::path& manifest) {
  const fs::path rel(relative);
  if (relative.empty()) throw ErrorInFile(manifest, "empty path");
  if (rel.is_absolute()) {
    throw ErrorInFile(manifest, "path '" + relative + "' is absolute; paths must be relative");
  }
  int depth = 0;
  for (const fs::path& part : rel.lexically_normal()) {
    if (part == "..")
      --depth;
    else if (part != "." && !part.empty())
      ++depth;
    if (depth < 0) {
      throw ErrorInFile(manifest, "path '" + relative + "' leaves its folder ('..' escape)");
    }
  }
  return base / rel.lexically_normal();
}

}  // namespace strata
