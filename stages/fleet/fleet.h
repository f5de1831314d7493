#pragma once
// strata-fleet: many logs compiled as one fleet (formats/fleet), locally with `make -j` over the
// rows or on a Slurm cluster as one job array per building. Each row's task runs the unchanged
// `make map` chain into a temporary folder beside its bundle and renames it into place, keyed
// on the hash of the row's inputs and options (formats/fleet/README.md).
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "formats/fleet/fleet.h"

namespace strata::fleet {

// Where a fleet run finds its tools and writes its bundles.
struct Context {
  Fleet fleet;                 // the rows (log paths resolved)
  std::filesystem::path out;   // OUT: OUT/<building>/<name>/ per row
  std::filesystem::path repo;  // the checkout whose Makefile runs `make map`
  std::filesystem::path bin;   // the strata tools `make map` runs (BIN)
};

// Reads the fleet file and makes the paths absolute.
Context MakeContext(const std::filesystem::path& fleet_file, const std::filesystem::path& out,
                    const std::filesystem::path& repo, const std::filesystem::path& bin);

// SHA-256 of the tools and the Make chain a row runs: every BIN/strata-* executable, the
// repository's Makefile and pipelines/*.mk. A rebuilt tool or a changed rule changes every key.
std::string ToolsHash(const Context& context);
// SHA-256 of a log's bytes: a file's, or a folder's files with their relative paths.
std::string LogHash(const std::filesystem::path& log);
// The row's key: the log's bytes, the row's make options and the tools.
std::string RowKey(const Row& row, const std::string& tools_hash);

// The files of a row (formats/fleet/README.md).
std::filesystem::path BundleDir(const Context& context, const Row& row);
std::filesystem::path StampFile(const Context& context, const Row& row);
std::filesystem::path RecordFile(const Context& context, const Row& row);
std::filesystem::path RowLogFile(const Context& context, const Row& row);

// What is known of a row: its bundle is current, its last attempt's record, the Slurm job.
struct RowStatus {
  size_t index = 0;
  std::string key;
  // pending (not run with this key), queued, running, done, failed (our error: a stage's exit
  // code and message), slurm-failed (Slurm ended it: NODE_FAIL, TIMEOUT, OUT_OF_MEMORY,
  // CANCELLED, ...), interrupted (a local attempt that was killed).
  std::string state;
  int exit_code = 0;
  std::string error;    // the first error line of the attempt, or Slurm's reason
  std::string engine;   // local or slurm
  std::string job;      // Slurm job id of the last attempt ("12_3")
  int restarts = 0;     // Slurm's requeue count of that job
  double wall_s = 0;    // the bundle's stages, summed (resources.json)
  double peak_mib = 0;  // the largest stage peak (resources.json)
};

// The status of every row; `query_slurm` asks squeue/scontrol about rows a Slurm job holds.
std::vector<RowStatus> CollectStatus(const Context& context, bool query_slurm);
struct MergeStatus;
// Writes OUT/fleet.json (strata.fleet-status v1) and prints one line per row and per building's
// merge on `out`.
void WriteStatus(const Context& context, const std::vector<RowStatus>& rows,
                 const std::vector<MergeStatus>& merges, std::FILE* out);

// The rows a run would start: not done, not queued or running under Slurm, and not failed with
// the same key unless `retry_failed`.
std::vector<size_t> RowsToRun(const std::vector<RowStatus>& status, bool retry_failed);

// Runs one row: skips it when its bundle is current; else `make map` into a temporary folder,
// renamed into place on success, with the stamp and the row's record. Returns the exit code
// (the failing stage's own code when make failed). Holds an exclusive lock on the row for its
// whole run, so a duplicated task waits and then finds the row done.
int RunRow(const Context& context, size_t index, const std::string& engine);

// The local engine: OUT/.fleet/rows.mk with one rule per row to run (run by `make -k -j`).
void WriteLocalMakefile(const Context& context, const std::vector<size_t>& rows,
                        const std::filesystem::path& self, const std::filesystem::path& makefile);

struct SlurmOptions {
  std::string partition;       // empty: the cluster's default partition
  std::filesystem::path self;  // this executable, run by each task
};
// The Slurm engine: one job array per building over its rows to run; returns the job ids.
// Returns the array's job id per building.
std::map<std::string, std::string> SubmitSlurm(const Context& context,
                                               const std::vector<size_t>& rows,
                                               const SlurmOptions& options);
// Waits until no row of the fleet is queued or running under Slurm (or `timeout_s` passed).
bool WaitSlurm(const Context& context, double timeout_s);

// ---- A building's merge ---------------------------------------------------------------------
// The logs of one building are sessions of one map: once the building's rows have ended (Slurm:
// `afterany` on its array), every row that was mapped goes into one multi-session bundle,
// `make map DATA="LOG_1 LOG_2 ..."` into OUT/<building>/merged/, with the rows that failed listed
// in its manifest (`left_out`), so that one corrupt log never holds back a building's map. A
// building with a single mapped log has no merge: that row's bundle is its map.

// The buildings in the order they first appear in the fleet file.
std::vector<std::string> Buildings(const Context& context);
std::filesystem::path MergeDir(const Context& context, const std::string& building);
std::filesystem::path MergeStampFile(const Context& context, const std::string& building);
std::filesystem::path MergeRecordFile(const Context& context, const std::string& building);

struct MergeStatus {
  std::string building;
  std::string key;  // of the rows' outcomes the merge would take ("" while a row is active)
  // waiting (a row still queued or running), single (one log mapped: no merge), none (no log
  // mapped), pending, queued, running, done, failed, slurm-failed
  std::string state;
  std::vector<size_t> sessions;              // the rows merged, in fleet order
  std::vector<size_t> left_out;              // the building's rows that were not mapped
  std::vector<std::string> dropped_options;  // per-row options the rows do not share
  int exit_code = 0;
  std::string error;
  std::string engine;
  std::string job;
  double wall_s = 0;
};
// The merge of every building, from the rows' status.
std::vector<MergeStatus> CollectMergeStatus(const Context& context,
                                            const std::vector<RowStatus>& rows, bool query_slurm);
// Runs a building's merge (both engines' merge task): skips it when current, when a row is still
// active, or when fewer than two logs were mapped; else `make map` over the mapped rows' logs into
// a temporary folder renamed into place, with its stamp and record. Returns the exit code.
int RunMerge(const Context& context, const std::string& building, const std::string& engine);
// The Slurm engine: one merge job per building whose merge is not current, after its array
// (`afterany`) when `arrays` holds one for it; returns the job ids.
std::vector<std::string> SubmitSlurmMerges(const Context& context,
                                           const std::map<std::string, std::string>& arrays,
                                           const SlurmOptions& options);

// The Slurm resources of a row's task from its log's size (unless the row sets them).
struct TaskResources {
  long cpus = 1;
  long mem_mb = 1024;
  long time_min = 0;  // 0: no limit
};
TaskResources ResourcesFor(const Row& row, uint64_t log_bytes);

// The first line of a task's output that a strata tool printed as its error, or the last line.
std::string FirstErrorLine(const std::string& output);
// The exit code of the recipe that failed in make's output ("*** [...] Error N"), or `fallback`.
int FailedRecipeCode(const std::string& output, int fallback);
// The state of a Slurm job from `scontrol show job -o` output ("JobState=NODE_FAIL ...").
struct SlurmJobInfo {
  std::string state;  // RUNNING, PENDING, COMPLETED, FAILED, NODE_FAIL, ... or "" if unknown
  int restarts = 0;
  std::string reason;
};
SlurmJobInfo ParseScontrolJob(const std::string& output);

}  // namespace strata::fleet
