#include "tests/reliability/reliability_util.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <thread>

#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "tests/support/testing.h"

namespace strata::reliability {
namespace fs = std::filesystem;

std::map<std::string, std::string> HashTree(const fs::path& dir) {
  std::map<std::string, std::string> hashes;
  if (!fs::exists(dir)) return hashes;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    const std::string rel = entry.path().lexically_relative(dir).generic_string();
    if (rel == "resources.json") continue;
    hashes[rel] = Sha256OfFile(entry.path());
  }
  return hashes;
}

std::vector<std::string> TreeDifferences(const std::map<std::string, std::string>& a,
                                         const std::map<std::string, std::string>& b) {
  std::vector<std::string> diff;
  for (const auto& [name, sha] : a) {
    const auto it = b.find(name);
    if (it == b.end()) {
      diff.push_back(name + " (only in the first)");
    } else if (it->second != sha) {
      diff.push_back(name + " (bytes differ)");
    }
  }
  for (const auto& [name, sha] : b) {
    if (a.count(name) == 0) diff.push_back(name + " (only in the second)");
  }
  return diff;
}

std::vector<std::string> ManifestProblems(const fs::path& dir) {
  std::vector<std::string> problems;
  if (!fs::exists(dir)) return problems;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.path().filename() != "manifest.json") continue;
    try {
      const Json m = ReadJsonFile(entry.path());
      if (!m.contains("files")) continue;
      for (const Json& f : m.at("files")) {
        const fs::path p = entry.path().parent_path() / f.at("path").get<std::string>();
        if (!fs::is_regular_file(p)) {
          problems.push_back(entry.path().string() + " lists missing " + p.string());
        } else if (Sha256OfFile(p) != f.at("sha256").get<std::string>()) {
          problems.push_back(entry.path().string() + " lists " + p.string() +
                             " with another SHA-256 (incomplete file)");
        }
      }
    } catch (const std::exception& e) {
      problems.push_back(entry.path().string() + ": unreadable manifest: " + e.what());
    }
  }
  return problems;
}

bool RunAndKill(const std::vector<std::string>& argv, double kill_after_s) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  std::fflush(nullptr);  // else the child's freopen writes the parent's buffered output again
  const pid_t pid = fork();
  if (pid == 0) {
    // Quiet child: the progress lines are not needed.
    freopen("/dev/null", "w", stderr);
    freopen("/dev/null", "w", stdout);
    execv(args[0], args.data());
    _exit(127);
  }
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::microseconds(static_cast<int64_t>(kill_after_s * 1e6));
  int status = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    if (waitpid(pid, &status, WNOHANG) == pid) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
}

double TimeCommand(const std::string& command, int* exit_code, std::string* output) {
  const auto start = std::chrono::steady_clock::now();
  const testing::CommandResult r = testing::RunCommand(command);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (exit_code != nullptr) *exit_code = r.exit_code;
  if (output != nullptr) *output = r.output;
  return s;
}

}  // namespace strata::reliability
