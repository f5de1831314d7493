#include "stages/fleet/fleet.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <map>
#include <regex>
#include <thread>

#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "common/version.h"
#include "stages/fleet/process.h"

namespace strata::fleet {
namespace {

namespace fs = std::filesystem;

constexpr char kRowFormat[] = "strata.fleet-row";
constexpr char kStampFormat[] = "strata.fleet-stamp";
constexpr char kStatusFormat[] = "strata.fleet-status";
constexpr int kRowVersion = 1;
constexpr int kStampVersion = 1;
constexpr int kStatusVersion = 1;
constexpr char kMergeFormat[] = "strata.fleet-merge";
constexpr char kMergeStampFormat[] = "strata.fleet-merge-stamp";
constexpr char kLeftOutFormat[] = "strata.fleet-left-out";
constexpr int kMergeVersion = 1;

// Slurm states that end a job without our task having finished it.
bool IsSlurmFailure(const std::string& state) {
  return state == "NODE_FAIL" || state == "TIMEOUT" || state == "OUT_OF_MEMORY" ||
         state == "CANCELLED" || state == "BOOT_FAIL" || state == "DEADLINE" ||
         state == "PREEMPTED";
}
bool IsSlurmActive(const std::string& state) {
  return state == "PENDING" || state == "RUNNING" || state == "REQUEUED" ||
         state == "CONFIGURING" || state == "COMPLETING" || state == "REQUEUE_HOLD" ||
         state == "REQUEUE_FED" || state == "RESIZING" || state == "SUSPENDED";
}

std::optional<Json> ReadJsonIf(const fs::path& path, const char* format, int version) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return std::nullopt;
  const Json json = ReadJsonFile(path);
  if (!json.is_object() || json.value("format", "") != format) {
    throw ErrorInFile(path, std::string("expected format ") + format);
  }
  if (json.value("version", -1) != version) {
    throw ErrorInFile(
        path, std::string(format) + " version " + json.value("version", Json()).dump() +
                  " is not supported (this build reads version " + std::to_string(version) + ")");
  }
  return json;
}

std::string Attempt(const std::string& engine) {
  if (engine == "slurm") {
    const char* job = std::getenv("SLURM_JOB_ID");
    const char* restart = std::getenv("SLURM_RESTART_COUNT");
    return std::string("s") + (job ? job : "0") + "." + (restart ? restart : "0");
  }
  return "p" + std::to_string(getpid());
}

std::string SlurmJobOfTask() {
  const char* array = std::getenv("SLURM_ARRAY_JOB_ID");
  const char* task = std::getenv("SLURM_ARRAY_TASK_ID");
  if (array && task) return std::string(array) + "_" + task;
  const char* job = std::getenv("SLURM_JOB_ID");
  return job ? job : "";
}

// An exclusive lock on a row for one task's whole run (released by the kernel when the task
// dies, so a requeued task is never locked out by a killed one).
class RowLock {
 public:
  explicit RowLock(const fs::path& path) {
    fd_ = open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) throw ErrorInFile(path, "cannot open the row's lock file");
    while (flock(fd_, LOCK_EX) != 0) {
      if (errno != EINTR) throw ErrorInFile(path, "cannot lock the row");
    }
  }
  ~RowLock() { close(fd_); }
  RowLock(const RowLock&) = delete;
  RowLock& operator=(const RowLock&) = delete;

 private:
  int fd_ = -1;
};

void WriteRecord(const Context& context, const Row& row, const Json& fields) {
  Json json = Json::object();
  json["format"] = kRowFormat;
  json["version"] = kRowVersion;
  json["building"] = row.building;
  json["name"] = row.name;
  json["line"] = row.line;
  for (const auto& [k, v] : fields.items()) json[k] = v;
  const fs::path path = RecordFile(context, row);
  fs::create_directories(path.parent_path());
  WriteJsonFile(path, json);
}

// Removes what killed attempts of this row left beside its bundle (caller holds the row lock).
void RemoveStaleAttempts(const Context& context, const Row& row) {
  const fs::path dir = BundleDir(context, row).parent_path();
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return;
  const std::string tmp_prefix = "." + row.name + ".tmp.";
  const std::string old_prefix = "." + row.name + ".old.";
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n.rfind(tmp_prefix, 0) == 0 || n.rfind(old_prefix, 0) == 0) fs::remove_all(e.path());
  }
}

// Sum of the stages' wall times and their largest peak, from the bundle's resources.json.
void ReadResources(const fs::path& bundle, RowStatus* status) {
  std::error_code ec;
  const fs::path path = bundle / "resources.json";
  if (!fs::is_regular_file(path, ec)) return;
  try {
    const Json json = ReadJsonFile(path);
    const Json* stages = json.contains("stages") ? &json["stages"] : nullptr;
    if (stages == nullptr || !stages->is_array()) return;
    for (const Json& s : *stages) {
      status->wall_s += s.value("wall_s", 0.0);
      status->peak_mib = std::max(status->peak_mib, s.value("peak_rss_mib", 0.0));
    }
  } catch (const Error&) {
    // resources.json is a report, not part of the bundle's promise: a bad one shows as zeros.
  }
}

// A task the record says is queued or running under Slurm: what Slurm says of its job.
void ResolveSlurmState(const std::string& job, std::string* state, std::string* error,
                       int* restarts) {
  const ProcessResult r = RunCaptured({"scontrol", "show", "job", "-o", job});
  const SlurmJobInfo info = ParseScontrolJob(r.output);
  if (restarts != nullptr) *restarts = info.restarts;
  if (IsSlurmFailure(info.state)) {
    *state = "slurm-failed";
    *error = "Slurm " + info.state +
             (info.reason.empty() || info.reason == "None" ? "" : " (" + info.reason + ")");
  } else if (IsSlurmActive(info.state)) {
    *state = info.state == "RUNNING" ? "running" : "queued";
  } else if (info.state.empty()) {
    *state = "slurm-failed";
    *error = "Slurm no longer knows job " + job + " and the task left no result";
  } else {
    // COMPLETED or FAILED without our record being final: the task died before writing.
    *state = "slurm-failed";
    *error = "Slurm " + info.state + " before the task wrote its result";
  }
}

// A local task the record says is running: interrupted when its process is gone.
void ResolveLocalState(const Json& record, std::string* state, std::string* error) {
  const long long pid = record.value("pid", 0LL);
  if (pid <= 0 || kill(static_cast<pid_t>(pid), 0) != 0) {
    *state = "interrupted";
    *error = "the local task (pid " + std::to_string(pid) + ") ended without a result";
  }
}

}  // namespace

Context MakeContext(const fs::path& fleet_file, const fs::path& out, const fs::path& repo,
                    const fs::path& bin) {
  Context c;
  c.fleet = ReadFleet(fs::absolute(fleet_file).lexically_normal());
  c.out = fs::absolute(out).lexically_normal();
  c.repo = fs::absolute(repo).lexically_normal();
  c.bin = fs::absolute(bin).lexically_normal();
  if (!fs::exists(c.repo / "Makefile")) {
    throw UsageError("--repo " + c.repo.string() + " has no Makefile (the strata checkout)");
  }
  return c;
}

std::string ToolsHash(const Context& context) {
  std::vector<fs::path> files;
  for (const fs::directory_entry& e : fs::directory_iterator(context.bin)) {
    if (e.is_regular_file() && e.path().filename().string().rfind("strata-", 0) == 0) {
      files.push_back(e.path());
    }
  }
  files.push_back(context.repo / "Makefile");
  for (const fs::directory_entry& e : fs::directory_iterator(context.repo / "pipelines")) {
    if (e.path().extension() == ".mk") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  std::string text;
  for (const fs::path& f : files) text += f.filename().string() + " " + Sha256OfFile(f) + "\n";
  return Sha256Hex(text);
}

std::string LogHash(const fs::path& log) {
  std::error_code ec;
  if (fs::is_regular_file(log, ec)) return Sha256OfFile(log);
  if (!fs::is_directory(log, ec)) throw ErrorInFile(log, "no such log (file or folder)");
  std::vector<std::pair<std::string, fs::path>> files;
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(log)) {
    if (e.is_regular_file()) {
      files.emplace_back(e.path().lexically_relative(log).generic_string(), e.path());
    }
  }
  std::sort(files.begin(), files.end());
  std::string text;
  for (const auto& [rel, path] : files) text += rel + " " + Sha256OfFile(path) + "\n";
  return Sha256Hex(text);
}

std::string RowKey(const Row& row, const std::string& tools_hash) {
  auto options = MakeOptions(row);
  std::sort(options.begin(), options.end());
  std::string text = "strata.fleet-key 1\nstrata " + std::string(kVersion) + "\ntools " +
                     tools_hash + "\nlog " + LogHash(row.log) + "\n";
  for (const auto& [k, v] : options) text += "option " + k + "=" + v + "\n";
  return Sha256Hex(text);
}

fs::path BundleDir(const Context& c, const Row& row) { return c.out / row.building / row.name; }
fs::path StampFile(const Context& c, const Row& row) {
  return c.out / row.building / (row.name + ".stamp");
}
fs::path RecordFile(const Context& c, const Row& row) {
  return c.out / ".fleet" / "rows" / row.building / (row.name + ".json");
}
fs::path RowLogFile(const Context& c, const Row& row) {
  return c.out / ".fleet" / "rows" / row.building / (row.name + ".log");
}

std::string FirstErrorLine(const std::string& output) {
  static const std::regex kToolError("^strata-[a-z0-9-]+: (usage )?error: .*");
  std::string last;
  size_t start = 0;
  while (start < output.size()) {
    size_t end = output.find('\n', start);
    if (end == std::string::npos) end = output.size();
    const std::string line = output.substr(start, end - start);
    if (std::regex_match(line, kToolError)) return line;
    if (!line.empty()) last = line;
    start = end + 1;
  }
  return last;
}

int FailedRecipeCode(const std::string& output, int fallback) {
  static const std::regex kRecipe(R"(\*\*\* \[[^\]]*\] Error ([0-9]+))");
  int code = fallback;
  for (auto it = std::sregex_iterator(output.begin(), output.end(), kRecipe);
       it != std::sregex_iterator(); ++it) {
    code = std::stoi((*it)[1].str());
    break;  // the innermost make reports first: the stage's own exit code
  }
  return code;
}

SlurmJobInfo ParseScontrolJob(const std::string& output) {
  SlurmJobInfo info;
  std::smatch m;
  if (std::regex_search(output, m, std::regex(R"(JobState=([A-Z_]+))"))) info.state = m[1];
  if (std::regex_search(output, m, std::regex(R"(Restarts=([0-9]+))"))) {
    info.restarts = std::stoi(m[1]);
  }
  if (std::regex_search(output, m, std::regex(R"(Reason=([^ \n]+))"))) info.reason = m[1];
  return info;
}

TaskResources ResourcesFor(const Row& row, uint64_t log_bytes) {
  // From the measured per-log figures (README "Many logs"): a few hundred MiB for the bundled
  // ward, growing with the log's size; two cores once a log is large enough to keep them busy.
  const uint64_t mib = log_bytes >> 20;
  TaskResources r;
  r.cpus = mib >= 64 ? 2 : 1;
  r.mem_mb = static_cast<long>(std::min<uint64_t>(1024 + 8 * mib, 64 * 1024));
  r.cpus = SlurmResource(row, "SLURM_CPUS", r.cpus);
  r.mem_mb = SlurmResource(row, "SLURM_MEM_MB", r.mem_mb);
  r.time_min = SlurmResource(row, "SLURM_TIME_MIN", 0);
  return r;
}

std::vector<RowStatus> CollectStatus(const Context& context, bool query_slurm) {
  const std::string tools = ToolsHash(context);
  std::vector<RowStatus> rows;
  for (size_t i = 0; i < context.fleet.rows.size(); ++i) {
    const Row& row = context.fleet.rows[i];
    RowStatus s;
    s.index = i;
    s.state = "pending";
    try {
      s.key = RowKey(row, tools);
    } catch (const Error& e) {
      s.state = "failed";
      s.exit_code = 1;
      s.error = e.what();
      rows.push_back(s);
      continue;
    }
    const std::optional<Json> stamp =
        ReadJsonIf(StampFile(context, row), kStampFormat, kStampVersion);
    const std::optional<Json> record =
        ReadJsonIf(RecordFile(context, row), kRowFormat, kRowVersion);
    if (record && record->value("key", "") == s.key) {
      s.engine = record->value("engine", "");
      s.job = record->value("job", "");
      s.exit_code = record->value("exit_code", 0);
      s.error = record->value("error", "");
    }
    if (stamp && stamp->value("key", "") == s.key && fs::is_directory(BundleDir(context, row))) {
      s.state = "done";
      s.exit_code = 0;
      s.error.clear();
      ReadResources(BundleDir(context, row), &s);
    } else if (record && record->value("key", "") == s.key) {
      s.state = record->value("state", "pending");
      if ((s.state == "queued" || s.state == "running") && s.engine == "slurm" && query_slurm &&
          !s.job.empty()) {
        ResolveSlurmState(s.job, &s.state, &s.error, &s.restarts);
      } else if (s.state == "running" && s.engine == "local") {
        ResolveLocalState(*record, &s.state, &s.error);
      }
    }
    rows.push_back(s);
  }
  return rows;
}

void WriteStatus(const Context& context, const std::vector<RowStatus>& rows,
                 const std::vector<MergeStatus>& merges, std::FILE* out) {
  Json json = Json::object();
  json["format"] = kStatusFormat;
  json["version"] = kStatusVersion;
  json["fleet"] = context.fleet.file.filename().string();
  Json counts = Json::object();
  Json list = Json::array();
  std::fprintf(out, "%-16s %-24s %-13s %4s %8s %9s  %s\n", "building", "log", "state", "exit",
               "wall_s", "peak_MiB", "error");
  for (const RowStatus& s : rows) {
    const Row& row = context.fleet.rows[s.index];
    counts[s.state] = counts.value(s.state, 0) + 1;
    Json r = Json::object();
    r["building"] = row.building;
    r["name"] = row.name;
    r["line"] = row.line;
    r["log"] = row.log.generic_string();
    r["state"] = s.state;
    r["exit_code"] = s.exit_code;
    r["error"] = s.error;
    r["engine"] = s.engine;
    r["job"] = s.job;
    r["restarts"] = s.restarts;
    r["wall_s"] = std::round(s.wall_s * 1000) / 1000;
    r["peak_mib"] = std::round(s.peak_mib * 10) / 10;
    r["key"] = s.key;
    list.push_back(r);
    std::fprintf(out, "%-16s %-24s %-13s %4d %8.1f %9.1f  %s\n", row.building.c_str(),
                 row.name.c_str(), s.state.c_str(), s.exit_code, s.wall_s, s.peak_mib,
                 s.error.c_str());
  }
  json["counts"] = counts;
  json["rows"] = list;
  Json merge_list = Json::array();
  for (const MergeStatus& m : merges) {
    Json names = Json::array(), left = Json::array();
    for (size_t i : m.sessions) names.push_back(context.fleet.rows[i].name);
    for (size_t i : m.left_out) left.push_back(context.fleet.rows[i].name);
    Json r = Json::object();
    r["building"] = m.building;
    r["state"] = m.state;
    r["sessions"] = names;
    r["left_out"] = left;
    r["dropped_options"] = m.dropped_options;
    r["exit_code"] = m.exit_code;
    r["error"] = m.error;
    r["engine"] = m.engine;
    r["job"] = m.job;
    r["wall_s"] = std::round(m.wall_s * 1000) / 1000;
    r["key"] = m.key;
    merge_list.push_back(r);
    const std::string what = std::to_string(m.sessions.size()) + " sessions, " +
                             std::to_string(m.left_out.size()) + " left out";
    std::fprintf(out, "%-16s %-24s %-13s %4d %8.1f %9s  %s\n", m.building.c_str(),
                 (std::string(kMergedName) + " (" + what + ")").c_str(), m.state.c_str(),
                 m.exit_code, m.wall_s, "", m.error.c_str());
  }
  json["merges"] = merge_list;
  fs::create_directories(context.out);
  WriteJsonFile(context.out / "fleet.json", json);
}

std::vector<size_t> RowsToRun(const std::vector<RowStatus>& status, bool retry_failed) {
  std::vector<size_t> rows;
  for (const RowStatus& s : status) {
    if (s.state == "done" || s.state == "queued" || s.state == "running") continue;
    if (s.state == "failed" && !retry_failed) continue;
    rows.push_back(s.index);
  }
  return rows;
}

namespace {

// How a `make map` of a row or a building's merge ended.
struct MakeMapRun {
  int exit_code = 0;  // 0: OUT holds a manifest; else the failed recipe's code
  std::string error;  // the first error line of its log
};

// `make map DATA=data OUT=tmp` with the given make options, its output in `log`. The inner make
// is a fresh one: no jobserver of an outer `make fleet` leaks into it. On failure `tmp` is
// removed.
MakeMapRun RunMakeMap(const Context& context, const std::string& data, const fs::path& tmp,
                      const std::vector<std::pair<std::string, std::string>>& options,
                      const fs::path& log) {
  fs::remove(log);
  unsetenv("MAKEFLAGS");
  unsetenv("MFLAGS");
  unsetenv("MAKELEVEL");
  std::vector<std::string> argv = {"make",
                                   "-C",
                                   context.repo.string(),
                                   "--no-print-directory",
                                   "map",
                                   "MAP_BUILD=",
                                   "BIN=" + context.bin.string(),
                                   "DATA=" + data,
                                   "OUT=" + tmp.string()};
  for (const auto& [k, v] : options) argv.push_back(k + "=" + v);
  const ProcessResult result = RunLogged(argv, log);
  if (result.exit_code == 0 && fs::exists(tmp / "manifest.json")) return {};
  std::string output;
  try {
    output = ReadFileText(log, uint64_t{64} << 20);
  } catch (const Error&) {
  }
  std::error_code ec;
  fs::remove_all(tmp, ec);
  return {FailedRecipeCode(output, result.exit_code == 0 ? 1 : result.exit_code),
          FirstErrorLine(output)};
}

// `tmp` renamed into place as `dir`; the earlier `dir` goes aside to `old` first and is removed.
void MoveIntoPlace(const fs::path& tmp, const fs::path& dir, const fs::path& old) {
  if (fs::exists(dir)) fs::rename(dir, old);
  fs::rename(tmp, dir);
  std::error_code ec;
  fs::remove_all(old, ec);
}

}  // namespace

int RunRow(const Context& context, size_t index, const std::string& engine) {
  if (index >= context.fleet.rows.size()) {
    throw UsageError("--row " + std::to_string(index) + ": the fleet has " +
                     std::to_string(context.fleet.rows.size()) + " rows");
  }
  const Row& row = context.fleet.rows[index];
  const fs::path bundle = BundleDir(context, row);
  fs::create_directories(bundle.parent_path());
  fs::create_directories(RecordFile(context, row).parent_path());
  RowLock lock(bundle.parent_path() / ("." + row.name + ".lock"));
  RemoveStaleAttempts(context, row);

  const std::string attempt = Attempt(engine);
  const std::string job = engine == "slurm" ? SlurmJobOfTask() : "";
  const auto started = std::chrono::steady_clock::now();
  std::string key;
  try {
    key = RowKey(row, ToolsHash(context));
  } catch (const Error& e) {
    WriteRecord(context, row,
                {{"key", ""},
                 {"state", "failed"},
                 {"exit_code", 1},
                 {"error", e.what()},
                 {"engine", engine},
                 {"job", job},
                 {"attempt", attempt}});
    std::fprintf(stderr, "strata-fleet: error: %s\n", e.what());
    return 1;
  }
  if (const auto stamp = ReadJsonIf(StampFile(context, row), kStampFormat, kStampVersion);
      stamp && stamp->value("key", "") == key && fs::is_directory(bundle)) {
    std::fprintf(stderr, "strata-fleet: %s/%s is current (key %.12s), nothing to do\n",
                 row.building.c_str(), row.name.c_str(), key.c_str());
    return 0;
  }
  WriteRecord(context, row,
              {{"key", key},
               {"state", "running"},
               {"engine", engine},
               {"job", job},
               {"attempt", attempt},
               {"pid", static_cast<long long>(getpid())}});

  const fs::path tmp =
      bundle.parent_path() / ("." + row.name + ".tmp." + key.substr(0, 12) + "." + attempt);
  const MakeMapRun run =
      RunMakeMap(context, row.log.string(), tmp, MakeOptions(row), RowLogFile(context, row));
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  if (run.exit_code != 0) {
    const int code = run.exit_code;
    const std::string& error = run.error;
    WriteRecord(context, row,
                {{"key", key},
                 {"state", "failed"},
                 {"exit_code", code},
                 {"error", error},
                 {"engine", engine},
                 {"job", job},
                 {"attempt", attempt},
                 {"wall_s", std::round(wall * 1000) / 1000}});
    std::fprintf(stderr, "strata-fleet: %s/%s failed (exit %d): %s\n", row.building.c_str(),
                 row.name.c_str(), code, error.c_str());
    return code;
  }
  // Into place: the old stamp goes first, so a crash between the renames leaves a row that
  // is not current (and is run again), never a stamp that vouches for another bundle.
  fs::remove(StampFile(context, row));
  MoveIntoPlace(tmp, bundle, bundle.parent_path() / ("." + row.name + ".old." + attempt));
  Json stamp = Json::object();
  stamp["format"] = kStampFormat;
  stamp["version"] = kStampVersion;
  stamp["key"] = key;
  stamp["building"] = row.building;
  stamp["name"] = row.name;
  WriteJsonFile(StampFile(context, row), stamp);
  WriteRecord(context, row,
              {{"key", key},
               {"state", "done"},
               {"exit_code", 0},
               {"error", ""},
               {"engine", engine},
               {"job", job},
               {"attempt", attempt},
               {"wall_s", std::round(wall * 1000) / 1000}});
  std::fprintf(stderr, "strata-fleet: %s/%s done in %.1f s\n", row.building.c_str(),
               row.name.c_str(), wall);
  return 0;
}

void WriteLocalMakefile(const Context& context, const std::vector<size_t>& rows,
                        const fs::path& self, const fs::path& makefile) {
  std::string text =
      "# strata-fleet: the local engine's rules, one per row to run (`make -k -j` over them).\n"
      ".PHONY: all";
  for (size_t i : rows) text += " row-" + std::to_string(i);
  text += "\nall:";
  for (size_t i : rows) text += " row-" + std::to_string(i);
  text += "\n";
  for (size_t i : rows) {
    const Row& row = context.fleet.rows[i];
    text += "# " + row.building + "/" + row.name + " (line " + std::to_string(row.line) + ")\n";
    text += "row-" + std::to_string(i) + ":\n\t@'" + self.string() + "' run-row '" +
            context.fleet.file.string() + "' --out '" + context.out.string() + "' --repo '" +
            context.repo.string() + "' --bin '" + context.bin.string() + "' --row " +
            std::to_string(i) + " --engine local\n";
  }
  // The buildings' merges, run once the rows have ended (`make -f … merges`).
  text += ".PHONY: merges\nmerges:";
  std::string merge_rules;
  for (const std::string& b : Buildings(context)) {
    text += " merge-" + b;
    merge_rules += "merge-" + b + ":\n\t@'" + self.string() + "' merge '" +
                   context.fleet.file.string() + "' --out '" + context.out.string() + "' --repo '" +
                   context.repo.string() + "' --bin '" + context.bin.string() + "' --building '" +
                   b + "' --engine local\n";
  }
  text += "\n" + merge_rules;
  fs::create_directories(makefile.parent_path());
  WriteFileAtomic(makefile, text);
}

std::map<std::string, std::string> SubmitSlurm(const Context& context,
                                               const std::vector<size_t>& rows,
                                               const SlurmOptions& options) {
  // One array per building, in the order the buildings first appear.
  std::vector<std::string> order;
  std::map<std::string, std::vector<size_t>> by_building;
  for (size_t i : rows) {
    const std::string& b = context.fleet.rows[i].building;
    if (!by_building.count(b)) order.push_back(b);
    by_building[b].push_back(i);
  }
  const fs::path dir = context.out / ".fleet" / "slurm";
  fs::create_directories(dir);
  const std::string tools = ToolsHash(context);
  std::map<std::string, std::string> jobs;
  for (const std::string& building : order) {
    const std::vector<size_t>& indices = by_building[building];
    TaskResources res;
    res.cpus = 0;
    res.mem_mb = 0;
    std::string array;
    for (size_t i : indices) {
      const Row& row = context.fleet.rows[i];
      uint64_t bytes = 0;
      std::error_code ec;
      if (fs::is_regular_file(row.log, ec)) {
        bytes = fs::file_size(row.log);
      } else if (fs::is_directory(row.log, ec)) {
        for (const auto& e : fs::recursive_directory_iterator(row.log)) {
          if (e.is_regular_file()) bytes += e.file_size();
        }
      }
      // An array shares one resource request: the largest of its rows'.
      const TaskResources r = ResourcesFor(row, bytes);
      res.cpus = std::max(res.cpus, r.cpus);
      res.mem_mb = std::max(res.mem_mb, r.mem_mb);
      res.time_min = std::max(res.time_min, r.time_min);
      array += (array.empty() ? "" : ",") + std::to_string(i);
    }
    const fs::path script = dir / (building + ".sh");
    WriteFileAtomic(script,
                    "#!/bin/bash\n"
                    "# strata-fleet: one task of building " +
                        building +
                        "'s array; the task id is the row's index in the fleet file.\n"
                        "exec '" +
                        options.self.string() + "' run-row '" + context.fleet.file.string() +
                        "' --out '" + context.out.string() + "' --repo '" + context.repo.string() +
                        "' --bin '" + context.bin.string() +
                        "' --row \"$SLURM_ARRAY_TASK_ID\" --engine slurm\n");
    fs::permissions(script, fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec,
                    fs::perm_options::add);
    std::vector<std::string> argv = {"sbatch",
                                     "--parsable",
                                     "--job-name=strata-" + building,
                                     "--array=" + array,
                                     "--requeue",
                                     "--cpus-per-task=" + std::to_string(res.cpus),
                                     "--mem=" + std::to_string(res.mem_mb),
                                     "--chdir=" + context.repo.string(),
                                     "--output=" + (dir / (building + "_%A_%a.out")).string()};
    if (res.time_min > 0) argv.push_back("--time=" + std::to_string(res.time_min));
    if (!options.partition.empty()) argv.push_back("--partition=" + options.partition);
    argv.push_back(script.string());
    const ProcessResult r = RunCaptured(argv);
    if (r.exit_code != 0) {
      throw Error("strata-fleet: sbatch for building " + building + " failed (exit " +
                  std::to_string(r.exit_code) + "): " + FirstErrorLine(r.output));
    }
    std::string id = r.output.substr(0, r.output.find_first_of(";\n"));
    jobs[building] = id;
    for (size_t i : indices) {
      WriteRecord(context, context.fleet.rows[i],
                  {{"key", RowKey(context.fleet.rows[i], tools)},
                   {"state", "queued"},
                   {"engine", "slurm"},
                   {"job", id + "_" + std::to_string(i)}});
    }
    std::fprintf(stderr,
                 "strata-fleet: building %s: job array %s over rows %s (%ld CPUs, %ld MB)\n",
                 building.c_str(), id.c_str(), array.c_str(), res.cpus, res.mem_mb);
  }
  return jobs;
}

bool WaitSlurm(const Context& context, double timeout_s) {
  // The jobs the rows' records name (no log hashing: this polls every two seconds).
  std::vector<std::string> jobs;
  for (const Row& row : context.fleet.rows) {
    const std::optional<Json> record =
        ReadJsonIf(RecordFile(context, row), kRowFormat, kRowVersion);
    if (!record || record->value("engine", "") != "slurm") continue;
    const std::string state = record->value("state", "");
    if (state == "queued" || state == "running") jobs.push_back(record->value("job", ""));
  }
  for (const std::string& b : Buildings(context)) {
    const std::optional<Json> record =
        ReadJsonIf(MergeRecordFile(context, b), kMergeFormat, kMergeVersion);
    if (!record || record->value("engine", "") != "slurm") continue;
    const std::string state = record->value("state", "");
    if (state == "queued" || state == "running") jobs.push_back(record->value("job", ""));
  }
  if (jobs.empty()) return true;
  std::string list;
  for (const std::string& j : jobs) list += (list.empty() ? "" : ",") + j;
  const auto start = std::chrono::steady_clock::now();
  while (true) {
    const ProcessResult r = RunCaptured({"squeue", "-h", "-o", "%i", "-j", list});
    // squeue exits non-zero once every job it was asked about has left the queue.
    if (r.exit_code != 0 || r.output.find_first_not_of(" \n") == std::string::npos) return true;
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() >
        timeout_s) {
      return false;
    }
    std::this_thread::sleep_for(std::chrono::seconds(2));
  }
}

// ---- A building's merge ---------------------------------------------------------------------

std::vector<std::string> Buildings(const Context& context) {
  std::vector<std::string> order;
  for (const Row& row : context.fleet.rows) {
    if (std::find(order.begin(), order.end(), row.building) == order.end()) {
      order.push_back(row.building);
    }
  }
  return order;
}

fs::path MergeDir(const Context& c, const std::string& building) {
  return c.out / building / kMergedName;
}
fs::path MergeStampFile(const Context& c, const std::string& building) {
  return c.out / building / (std::string(kMergedName) + ".stamp");
}
fs::path MergeRecordFile(const Context& c, const std::string& building) {
  return c.out / ".fleet" / "merges" / (building + ".json");
}

namespace {

fs::path MergeLogFile(const Context& c, const std::string& building) {
  return c.out / ".fleet" / "merges" / (building + ".log");
}
fs::path LeftOutFile(const Context& c, const std::string& building) {
  return c.out / ".fleet" / "merges" / (building + ".left-out.json");
}

void WriteMergeRecord(const Context& context, const std::string& building, const Json& fields) {
  Json json = Json::object();
  json["format"] = kMergeFormat;
  json["version"] = kMergeVersion;
  json["building"] = building;
  for (const auto& [k, v] : fields.items()) json[k] = v;
  const fs::path path = MergeRecordFile(context, building);
  fs::create_directories(path.parent_path());
  WriteJsonFile(path, json);
}

// The make options every merged row has (the merge is one `make map` for all its sessions);
// the others are reported as dropped.
std::vector<std::pair<std::string, std::string>> SharedOptions(const Context& context,
                                                               const std::vector<size_t>& sessions,
                                                               std::vector<std::string>* dropped) {
  std::vector<std::pair<std::string, std::string>> shared;
  if (sessions.empty()) return shared;
  shared = MakeOptions(context.fleet.rows[sessions.front()]);
  std::sort(shared.begin(), shared.end());
  for (size_t i : sessions) {
    auto options = MakeOptions(context.fleet.rows[i]);
    std::sort(options.begin(), options.end());
    std::vector<std::pair<std::string, std::string>> both;
    std::set_intersection(shared.begin(), shared.end(), options.begin(), options.end(),
                          std::back_inserter(both));
    shared = both;
  }
  for (size_t i : sessions) {
    for (const auto& [k, v] : MakeOptions(context.fleet.rows[i])) {
      if (std::find(shared.begin(), shared.end(), std::make_pair(k, v)) == shared.end()) {
        dropped->push_back(context.fleet.rows[i].name + ": " + k + "=" + v);
      }
    }
  }
  return shared;
}

// The merge of one building from its rows' status (no Slurm query, no record).
MergeStatus PlanMerge(const Context& context, const std::string& building,
                      const std::vector<RowStatus>& rows) {
  MergeStatus m;
  m.building = building;
  bool active = false;
  for (const RowStatus& r : rows) {
    if (context.fleet.rows[r.index].building != building) continue;
    if (r.state == "done") {
      m.sessions.push_back(r.index);
    } else {
      m.left_out.push_back(r.index);
      active |= r.state == "queued" || r.state == "running" || r.state == "pending";
    }
  }
  const auto shared = SharedOptions(context, m.sessions, &m.dropped_options);
  if (active) {
    m.state = "waiting";
  } else if (m.sessions.empty()) {
    m.state = "none";
  } else if (m.sessions.size() == 1) {
    m.state = "single";
  } else {
    m.state = "pending";
    // The key: the merged rows' own keys, the left-out rows' outcomes and the shared options.
    std::string text = "strata.fleet-merge-key 1\nstrata " + std::string(kVersion) + "\n";
    for (const RowStatus& r : rows) {
      const Row& row = context.fleet.rows[r.index];
      if (row.building != building) continue;
      text += r.state == "done" ? "session " + row.name + " " + r.key + "\n"
                                : "left-out " + row.name + " " + r.state + " " +
                                      std::to_string(r.exit_code) + " " + r.error + "\n";
    }
    for (const auto& [k, v] : shared) text += "option " + k + "=" + v + "\n";
    m.key = Sha256Hex(text);
  }
  return m;
}

}  // namespace

std::vector<MergeStatus> CollectMergeStatus(const Context& context,
                                            const std::vector<RowStatus>& rows, bool query_slurm) {
  std::vector<MergeStatus> merges;
  for (const std::string& building : Buildings(context)) {
    MergeStatus m = PlanMerge(context, building, rows);
    const std::optional<Json> record =
        ReadJsonIf(MergeRecordFile(context, building), kMergeFormat, kMergeVersion);
    const std::string recorded = record ? record->value("state", "") : "";
    const bool queued_job = record && record->value("engine", "") == "slurm" &&
                            (recorded == "queued" || recorded == "running");
    if (queued_job) {
      // A submitted merge job: its outcome is Slurm's until its task writes the record.
      m.engine = "slurm";
      m.job = record->value("job", "");
      m.state = recorded;
      if (query_slurm && !m.job.empty()) ResolveSlurmState(m.job, &m.state, &m.error, nullptr);
    } else if (!m.key.empty()) {
      const std::optional<Json> stamp =
          ReadJsonIf(MergeStampFile(context, building), kMergeStampFormat, kMergeVersion);
      if (stamp && stamp->value("key", "") == m.key &&
          fs::is_directory(MergeDir(context, building))) {
        m.state = "done";
      } else if (record && record->value("key", "") == m.key) {
        m.state = recorded;
        m.exit_code = record->value("exit_code", 0);
        m.error = record->value("error", "");
        if (m.state == "running" && record->value("engine", "") == "local") {
          ResolveLocalState(*record, &m.state, &m.error);
        }
      }
      if (record && record->value("key", "") == m.key) {
        m.engine = record->value("engine", "");
        m.job = record->value("job", "");
        m.wall_s = record->value("wall_s", 0.0);
      }
    }
    merges.push_back(m);
  }
  return merges;
}

int RunMerge(const Context& context, const std::string& building, const std::string& engine) {
  const std::vector<std::string> buildings = Buildings(context);
  if (std::find(buildings.begin(), buildings.end(), building) == buildings.end()) {
    throw UsageError("--building " + building + ": the fleet has no such building");
  }
  const fs::path dir = context.out / building;
  fs::create_directories(dir);
  RowLock lock(dir / ("." + std::string(kMergedName) + ".lock"));
  const std::string tmp_prefix = "." + std::string(kMergedName) + ".tmp.";
  const std::string old_prefix = "." + std::string(kMergedName) + ".old.";
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n.rfind(tmp_prefix, 0) == 0 || n.rfind(old_prefix, 0) == 0) fs::remove_all(e.path());
  }
  const std::string attempt = Attempt(engine);
  const std::string job = engine == "slurm" ? SlurmJobOfTask() : "";
  const MergeStatus plan = PlanMerge(context, building, CollectStatus(context, false));
  const auto ended = [&](const std::string& note) {
    WriteMergeRecord(context, building,
                     {{"key", plan.key},
                      {"state", plan.state},
                      {"note", note},
                      {"engine", engine},
                      {"job", job},
                      {"attempt", attempt}});
    std::fprintf(stderr, "strata-fleet: %s/%s: %s\n", building.c_str(), kMergedName, note.c_str());
    return 0;
  };
  if (plan.state == "waiting") return ended("a row of the building is still to run: not merged");
  if (plan.state == "none") return ended("no log of the building was mapped: nothing to merge");
  if (plan.state == "single")
    return ended("one log of the building was mapped: its bundle is the map");
  if (const auto stamp =
          ReadJsonIf(MergeStampFile(context, building), kMergeStampFormat, kMergeVersion);
      stamp && stamp->value("key", "") == plan.key &&
      fs::is_directory(MergeDir(context, building))) {
    WriteMergeRecord(context, building,
                     {{"key", plan.key}, {"state", "done"}, {"engine", engine}, {"job", job}});
    std::fprintf(stderr, "strata-fleet: %s/%s is current (key %.12s), nothing to do\n",
                 building.c_str(), kMergedName, plan.key.c_str());
    return 0;
  }

  // The rows left out, for the merged manifest (strata-bundle --left-out).
  Json left = Json::array();
  const std::vector<RowStatus> rows = CollectStatus(context, false);
  for (size_t i : plan.left_out) {
    const Row& row = context.fleet.rows[i];
    left.push_back({{"name", row.name},
                    {"line", row.line},
                    {"log", row.log.generic_string()},
                    {"state", rows[i].state},
                    {"exit_code", rows[i].exit_code},
                    {"error", rows[i].error}});
  }
  Json left_out = {{"format", kLeftOutFormat},
                   {"version", kMergeVersion},
                   {"building", building},
                   {"left_out", left}};
  fs::create_directories(LeftOutFile(context, building).parent_path());
  WriteJsonFile(LeftOutFile(context, building), left_out);

  WriteMergeRecord(context, building,
                   {{"key", plan.key},
                    {"state", "running"},
                    {"engine", engine},
                    {"job", job},
                    {"attempt", attempt},
                    {"pid", static_cast<long long>(getpid())}});
  const auto started = std::chrono::steady_clock::now();
  const fs::path tmp = dir / (tmp_prefix + plan.key.substr(0, 12) + "." + attempt);
  std::string data;
  for (size_t i : plan.sessions) {
    data += (data.empty() ? "" : " ") + context.fleet.rows[i].log.string();
  }
  std::vector<std::string> dropped;
  std::vector<std::pair<std::string, std::string>> options;
  std::string bundle_opts = "--left-out " + LeftOutFile(context, building).string();
  for (const auto& [k, v] : SharedOptions(context, plan.sessions, &dropped)) {
    if (k == "BUNDLE_OPTS") {
      bundle_opts += " " + v;
    } else {
      options.emplace_back(k, v);
    }
  }
  options.emplace_back("BUNDLE_OPTS", bundle_opts);
  const MakeMapRun run = RunMakeMap(context, data, tmp, options, MergeLogFile(context, building));
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  if (run.exit_code != 0) {
    const int code = run.exit_code;
    const std::string& error = run.error;
    WriteMergeRecord(context, building,
                     {{"key", plan.key},
                      {"state", "failed"},
                      {"exit_code", code},
                      {"error", error},
                      {"engine", engine},
                      {"job", job},
                      {"attempt", attempt},
                      {"wall_s", std::round(wall * 1000) / 1000}});
    std::fprintf(stderr, "strata-fleet: %s/%s failed (exit %d): %s\n", building.c_str(),
                 kMergedName, code, error.c_str());
    return code;
  }
  fs::remove(MergeStampFile(context, building));
  const fs::path final_dir = MergeDir(context, building);
  MoveIntoPlace(tmp, final_dir, dir / (old_prefix + attempt));
  WriteJsonFile(MergeStampFile(context, building), {{"format", kMergeStampFormat},
                                                    {"version", kMergeVersion},
                                                    {"key", plan.key},
                                                    {"building", building}});
  WriteMergeRecord(context, building,
                   {{"key", plan.key},
                    {"state", "done"},
                    {"exit_code", 0},
                    {"error", ""},
                    {"engine", engine},
                    {"job", job},
                    {"attempt", attempt},
                    {"wall_s", std::round(wall * 1000) / 1000}});
  std::fprintf(stderr, "strata-fleet: %s/%s done in %.1f s (%zu sessions, %zu left out)\n",
               building.c_str(), kMergedName, wall, plan.sessions.size(), plan.left_out.size());
  return 0;
}

std::vector<std::string> SubmitSlurmMerges(const Context& context,
                                           const std::map<std::string, std::string>& arrays,
                                           const SlurmOptions& options) {
  const std::vector<RowStatus> rows = CollectStatus(context, true);
  const std::vector<MergeStatus> merges = CollectMergeStatus(context, rows, true);
  const fs::path dir = context.out / ".fleet" / "slurm";
  fs::create_directories(dir);
  std::vector<std::string> jobs;
  for (const MergeStatus& m : merges) {
    const auto array = arrays.find(m.building);
    size_t building_rows = 0;
    TaskResources res;
    for (const Row& row : context.fleet.rows) {
      if (row.building != m.building) continue;
      ++building_rows;
      const TaskResources r = ResourcesFor(row, 0);
      res.cpus = std::max(res.cpus, r.cpus);
      res.mem_mb = std::max(res.mem_mb, r.mem_mb);
    }
    if (building_rows < 2) continue;  // one log: its bundle is the building's map
    // After a new array: the merge follows it whatever its tasks' outcome. Without one: only a
    // merge the rows' outcomes call for that has not run (or that Slurm ended).
    const bool after_array = array != arrays.end();
    if (!after_array && m.state != "pending" && m.state != "slurm-failed" &&
        m.state != "interrupted") {
      continue;
    }
    const fs::path script = dir / (m.building + ".merge.sh");
    WriteFileAtomic(script, "#!/bin/bash\n# strata-fleet: building " + m.building +
                                "'s merge, after its array.\nexec '" + options.self.string() +
                                "' merge '" + context.fleet.file.string() + "' --out '" +
                                context.out.string() + "' --repo '" + context.repo.string() +
                                "' --bin '" + context.bin.string() + "' --building '" + m.building +
                                "' --engine slurm\n");
    fs::permissions(script, fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec,
                    fs::perm_options::add);
    std::vector<std::string> argv = {"sbatch",
                                     "--parsable",
                                     "--job-name=strata-merge-" + m.building,
                                     "--requeue",
                                     "--cpus-per-task=" + std::to_string(res.cpus),
                                     "--mem=" + std::to_string(2 * res.mem_mb),
                                     "--chdir=" + context.repo.string(),
                                     "--output=" + (dir / (m.building + "_merge_%j.out")).string()};
    if (after_array) {
      argv.push_back("--dependency=afterany:" + array->second);
      argv.push_back("--kill-on-invalid-dep=no");
    }
    if (!options.partition.empty()) argv.push_back("--partition=" + options.partition);
    argv.push_back(script.string());
    const ProcessResult r = RunCaptured(argv);
    if (r.exit_code != 0) {
      throw Error("strata-fleet: sbatch of building " + m.building + "'s merge failed (exit " +
                  std::to_string(r.exit_code) + "): " + FirstErrorLine(r.output));
    }
    const std::string id = r.output.substr(0, r.output.find_first_of(";\n"));
    jobs.push_back(id);
    WriteMergeRecord(context, m.building,
                     {{"key", ""}, {"state", "queued"}, {"engine", "slurm"}, {"job", id}});
    std::fprintf(stderr, "strata-fleet: building %s: merge job %s%s\n", m.building.c_str(),
                 id.c_str(), after_array ? (" after array " + array->second).c_str() : "");
  }
  return jobs;
}

}  // namespace strata::fleet
