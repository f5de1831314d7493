#pragma once
// The fleet file (strata.fleet, version 1): one row per log, with its building and per-log
// options, the input of `strata-fleet` and `make fleet`. Spec: formats/fleet/README.md.
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace strata::fleet {

inline constexpr char kFleetFormat[] = "strata.fleet";
inline constexpr int kFleetVersion = 1;
// OUT/<building>/merged is the building's merged map: no log may take that name.
inline constexpr char kMergedName[] = "merged";

struct Row {
  int line = 0;               // 1-based line of the row in the fleet file (for messages)
  std::string building;       // [A-Za-z0-9._-]+; the rows of one building merge into one map
  std::string name;           // the log's name in its building: the bundle is OUT/building/name
  std::filesystem::path log;  // the log: absolute, or relative to the fleet file's folder
  // Make variables for this log's `make map`, in file order: PIPELINE, SEED, any <STAGE>_OPTS,
  // and the Slurm resources SLURM_CPUS, SLURM_MEM_MB, SLURM_TIME_MIN (never passed to make).
  std::vector<std::pair<std::string, std::string>> options;
};

struct Fleet {
  std::filesystem::path file;  // the fleet file as given
  std::vector<Row> rows;       // in file order
};

// Parses the text of a fleet file; `name` is used in error messages ("FILE:LINE: what").
// Log paths are kept as written.
Fleet ParseFleet(std::string_view text, const std::filesystem::path& name);
// Reads a fleet file and resolves relative log paths against its folder.
Fleet ReadFleet(const std::filesystem::path& path);

// The make variables of a row without the Slurm resource settings.
std::vector<std::pair<std::string, std::string>> MakeOptions(const Row& row);
// A Slurm resource setting of the row, or `fallback` when the row sets none.
long SlurmResource(const Row& row, std::string_view name, long fallback);

}  // namespace strata::fleet
