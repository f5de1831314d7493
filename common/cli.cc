#include "common/cli.h"

#include <sys/resource.h>

#include <chrono>
#include <iostream>
#include <thread>

#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "common/version.h"

namespace strata::cli {

Tool::Tool(std::string name, std::string description)
    : name_(std::move(name)), app_(std::move(description), name_) {
  app_.set_version_flag("--version", name_ + " " + kVersion);
  app_.option_defaults()->always_capture_default();
}

void Tool::AddOutOption(std::filesystem::path* out, bool required) {
  out_ = out;
  app_.add_option("--out", *out,
                  "Folder to write (created if missing); its manifest is written last")
      ->required(required);
}

void Tool::AddThreadsOption(int* threads) {
  app_.add_option("--threads", *threads,
                  "Worker threads (0 = all cores); outputs are identical for any value")
      ->check(CLI::NonNegativeNumber)
      ->envname(kThreadsVariable);
}

int DefaultThreads() {
  const unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 1 : static_cast<int>(n);
}

std::vector<std::pair<std::filesystem::path, std::filesystem::path>> PathPairs(
    const std::vector<std::filesystem::path>& paths, const std::string& pair) {
  if (paths.empty() || paths.size() % 2 != 0) {
    throw UsageError("expected " + pair + " pairs, got " + std::to_string(paths.size()) + " paths");
  }
  std::vector<std::pair<std::filesystem::path, std::filesystem::path>> pairs;
  for (size_t i = 0; i < paths.size(); i += 2) pairs.emplace_back(paths[i], paths[i + 1]);
  return pairs;
}

namespace {

Json& ResourceFigures() {
  static Json figures = Json::object();
  return figures;
}

void WriteResources(const std::string& tool, const std::filesystem::path& out, double wall_s) {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  Json json = {{"format", "strata.resources"},
               {"version", 1},
               {"tool", tool},
               {"wall_s", wall_s},
               {"cpu_s", usage.ru_utime.tv_sec + usage.ru_stime.tv_sec +
                             1e-6 * (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec)},
               {"peak_rss_mib", usage.ru_maxrss / 1024.0}};
  for (const auto& [key, value] : ResourceFigures().items()) json[key] = value;
  WriteJsonFile(out / "resources.json", json);
}

}  // namespace

void RecordResourceFigure(const std::string& key, double value) { ResourceFigures()[key] = value; }

int Tool::Run(int argc, char** argv, const std::function<void()>& body) {
  const auto start = std::chrono::steady_clock::now();
  try {
    app_.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app_.exit(e);  // prints help, version or the error
    return code == 0 ? kExitOk : kExitUsage;
  }
  const bool has_out = out_ != nullptr && !out_->empty();
  const bool write_own_resources = has_out && !keep_own_resources_;
  // resources.json is written just before the --out folder's manifest (WriteManifest's hook), so
  // the manifest stays the last file written and a failed resources.json leaves no manifest.
  bool resources_written = false;
  auto write_resources = [&] {
    const double wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    WriteResources(name_, *out_, wall_s);
    resources_written = true;
  };
  struct HookGuard {
    ~HookGuard() { SetBeforeManifestWrite({}); }
  } hook_guard;
  try {
    if (has_out) {
      // Temporaries of an atomic write cut short by a kill of an earlier run (never an output).
      RemoveStaleTemporaries(*out_);
      SetBeforeManifestWrite([&](const std::filesystem::path& dir) {
        std::error_code ec1, ec2;
        const auto a = std::filesystem::weakly_canonical(dir, ec1);
        const auto b = std::filesystem::weakly_canonical(*out_, ec2);
        if (write_own_resources && !ec1 && !ec2 && a == b) write_resources();
      });
    }
    body();
    if (write_own_resources && !resources_written) {
      // A tool whose --out folder has no manifest of its own.
      try {
        write_resources();
      } catch (...) {
        std::error_code ec;
        std::filesystem::remove(*out_ / "manifest.json", ec);
        throw;
      }
    }
    return kExitOk;
  } catch (const UsageError& e) {
    std::cerr << name_ << ": usage error: " << e.what() << "\n";
    return kExitUsage;
  } catch (const Error& e) {
    std::cerr << name_ << ": error: " << e.what() << "\n";
    return kExitFailed;
  } catch (const std::exception& e) {
    // Last resort for exceptions from PCL, OpenCV, Ceres and the standard library.
    std::cerr << name_ << ": error: " << e.what() << "\n";
    return kExitFailed;
  }
}

}  // namespace strata::cli
