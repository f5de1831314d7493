#include "tests/support/testing.h"

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace strata::testing {
namespace fs = std::filesystem;

fs::path SourceDir() {
  const char* env = std::getenv("STRATA_SOURCE_DIR");
#ifdef STRATA_DEFAULT_SOURCE_DIR
  if (env == nullptr) return fs::path(STRATA_DEFAULT_SOURCE_DIR);
#endif
  return env != nullptr ? fs::path(env) : fs::current_path();
}

fs::path DataRoot() {
  const char* env = std::getenv("STRATA_DATA");
  const fs::path root = (env != nullptr && *env) ? fs::path(env) : SourceDir() / "../shared/data";
  std::error_code ec;
  return fs::is_directory(root, ec) ? fs::weakly_canonical(root) : fs::path();
}

fs::path DataPath(const std::string& relative) {
  const fs::path root = DataRoot();
  if (root.empty()) return {};
  std::error_code ec;
  return fs::exists(root / relative, ec) ? root / relative : fs::path();
}

bool DataRequired() {
  const char* env = std::getenv("STRATA_REQUIRE_DATA");
  return env != nullptr && std::string(env) == "1";
}

fs::path ToolPath(const std::string& stage) {
  const char* env = std::getenv("STRATA_BIN");
#ifdef STRATA_DEFAULT_BIN
  if (env == nullptr) env = STRATA_DEFAULT_BIN;
#endif
  const fs::path bin = env != nullptr ? fs::path(env) : fs::current_path();
  return bin / ("strata-" + stage);
}

fs::path ScratchDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = std::string(info->test_suite_name()) + "." + info->name();
  for (char& c : name) {
    if (c == '/') c = '_';
  }
  const fs::path dir = fs::temp_directory_path() / "strata-tests" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

fs::path ProcessScratchDir(const std::string& name) {
  // Removes the folders this process made when it exits.
  struct Cleanup {
    std::vector<fs::path> dirs;
    ~Cleanup() {
      std::error_code ignored;
      for (const fs::path& d : dirs) fs::remove_all(d, ignored);
    }
  };
  static Cleanup cleanup;
  const fs::path dir =
      fs::temp_directory_path() / "strata-tests" / (name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  cleanup.dirs.push_back(dir);
  return dir;
}

CommandResult RunCommand(const std::string& command) {
  CommandResult result;
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return result;
  std::array<char, 4096> buffer{};
  size_t n;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
    result.output.append(buffer.data(), n);
  const int status = ::pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return result;
}

}  // namespace strata::testing
