#pragma once
// Helpers of the reliability tests: output trees by SHA-256, manifest consistency, running a tool
// with a deadline and killing it.
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace strata::reliability {

// SHA-256 of every regular file under `dir`, by path relative to it; resources.json (wall time,
// memory) is left out, as it is outside the byte-identical promise.
std::map<std::string, std::string> HashTree(const std::filesystem::path& dir);

// Names of the files that differ between two trees (missing on one side or different bytes).
std::vector<std::string> TreeDifferences(const std::map<std::string, std::string>& a,
                                         const std::map<std::string, std::string>& b);

// Checks every manifest.json under `dir`: each file it lists exists with the SHA-256 it records.
// Returns the problems found (empty when consistent).
std::vector<std::string> ManifestProblems(const std::filesystem::path& dir);

// Runs `argv` (argv[0] an executable path) and kills it with SIGKILL after `kill_after_s`
// seconds if it is still running. Returns true when it was killed, false when it exited first.
bool RunAndKill(const std::vector<std::string>& argv, double kill_after_s);

// Seconds a command line takes (through the shell); its exit code into *exit_code.
double TimeCommand(const std::string& command, int* exit_code, std::string* output);

}  // namespace strata::reliability
