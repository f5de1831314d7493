#include "common/error.h"

namespace strata {

Error ErrorAtLine(const std::filesystem::path& file, int64_t line, const std::string& what) {
  return Error(file.string() + ":" + std::to_string(line) + ": " + what);
}

Error ErrorAtOffset(const std::filesystem::path& file, uint64_t offset, const std::string& what) {
  return Error(file.string() + ": offset " + std::to_string(offset) + ": " + what);
}

Error ErrorInFile(const std::filesystem::path& file, const std::string& what) {
  return Error(file.string() + ": " + what);
}

}  // namespace strata
