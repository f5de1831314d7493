#pragma once
// Errors with context. Library code throws these; the tool wrapper (common/cli.h) turns them
// into one message and an exit code. Nothing in the library calls exit() or abort() on input.
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace strata {

// A failure caused by the data or the environment: exit code 1.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// A bad command line or configuration: exit code 2.
class UsageError : public std::runtime_error {
 public:
  explicit UsageError(const std::string& message) : std::runtime_error(message) {}
};

// "FILE:LINE: what" — for text formats (line is 1-based).
[[nodiscard]] Error ErrorAtLine(const std::filesystem::path& file, int64_t line,
                                const std::string& what);
// "FILE: offset N: what" — for binary formats.
[[nodiscard]] Error ErrorAtOffset(const std::filesystem::path& file, uint64_t offset,
                                  const std::string& what);
// "FILE: what" — when no finer position applies.
[[nodiscard]] Error ErrorInFile(const std::filesystem::path& file, const std::string& what);

}  // namespace strata
