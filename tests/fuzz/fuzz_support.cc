#include "tests/fuzz/fuzz_support.h"

#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <system_error>

#include "common/error.h"

namespace strata::fuzz {
namespace fs = std::filesystem;

const fs::path& ScratchFolder() {
  static const fs::path dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    fs::path d = fs::path(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") /
                 ("strata-fuzz-" + std::to_string(::getpid()));
    std::error_code ec;
    fs::remove_all(d, ec);
    fs::create_directories(d);
    // Removed at exit so replay runs leave nothing behind.
    static const fs::path to_remove = d;
    std::atexit([] {
      std::error_code e;
      fs::remove_all(to_remove, e);
    });
    return d;
  }();
  return dir;
}

void WriteBytes(const fs::path& path, std::string_view bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) std::abort();  // the scratch disk failing is not a finding about the reader
}

void ResetFolder(const fs::path& dir) {
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir);
}

namespace {
std::string& LastErrorStorage() {
  static std::string message;
  return message;
}
}  // namespace

void Guard(const std::function<void()>& read) {
  LastErrorStorage().clear();
  try {
    read();
  } catch (const Error& e) {
    LastErrorStorage() = e.what();
    if (LastErrorStorage().empty()) LastErrorStorage() = "(empty message)";
  }
}

const std::string& LastError() { return LastErrorStorage(); }

Selected Select(const uint8_t* data, size_t size, uint8_t choices) {
  Selected s;
  if (size == 0) return s;
  s.selector = static_cast<uint8_t>(data[0] % choices);
  s.rest = std::string_view(reinterpret_cast<const char*>(data) + 1, size - 1);
  return s;
}

std::string WithSelector(uint8_t selector, std::string_view bytes) {
  std::string s(1, static_cast<char>(selector));
  s.append(bytes);
  return s;
}

}  // namespace strata::fuzz
