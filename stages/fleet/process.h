#pragma once
// Child processes for the fleet engines: make for a row, sbatch/squeue/scontrol for Slurm.
#include <filesystem>
#include <string>
#include <vector>

namespace strata::fleet {

struct ProcessResult {
  int exit_code = 0;   // the child's exit status, or 128 + signal when a signal ended it
  std::string output;  // stdout and stderr, when captured
};

// Runs argv[0] (found on PATH) with stdout and stderr appended to `log` (created if missing).
// Throws Error when the program cannot be started.
ProcessResult RunLogged(const std::vector<std::string>& argv, const std::filesystem::path& log);
// Runs argv[0] with stdout and stderr captured (at most `max_bytes` kept).
ProcessResult RunCaptured(const std::vector<std::string>& argv, size_t max_bytes = 1 << 20);

}  // namespace strata::fleet
