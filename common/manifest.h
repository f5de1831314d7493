#pragma once
// Stage manifests: the JSON file every stage writes last into its output folder. A present
// manifest means a complete output; Make rules key on it.
//
// {
//   "format": "strata.posegraph",          // what the folder holds
//   "version": 1,                          // integer; readers refuse versions they don't know
//   "producer": {"tool": "strata-match", "version": "0.1.0"},
//   "inputs": [{"path": "../log/manifest.json", "sha256": "…"}],
//   "options": {…},                        // the effective options, defaults included
//   "units": {"length": "m", "angle": "rad", "time": "s"},
//   "frames": {…},                         // names of the frames the data is expressed in
//   "files": [{"role": "graph", "path": "graph.pgr", "sha256": "…"}],
//   …                                      // format-specific fields
// }
//
// Manifests hold nothing that changes between identical runs (no times, hosts or absolute
// paths), so the same inputs give byte-identical manifests.
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace strata {

using Json = nlohmann::ordered_json;

struct ManifestFile {
  std::string role;  // what the file is for, e.g. "graph", "scans"
  std::string path;  // relative to the manifest's folder
  std::string sha256;
};

struct Manifest {
  std::string format;
  int version = 1;
  std::string tool;          // producer tool, e.g. "strata-match"
  std::string tool_version;  // producer version
  std::vector<ManifestFile> inputs;
  Json options = Json::object();
  Json units = Json::object();
  Json frames = Json::object();
  std::vector<ManifestFile> files;
  Json extra = Json::object();  // format-specific fields, written after the common ones

  // Adds `path` (inside `dir`) to `files` with its SHA-256.
  void AddFile(const std::filesystem::path& dir, const std::string& role,
               const std::string& relative_path);
  // Adds an input by path with its SHA-256; the path is stored relative to `out_dir` when that
  // is possible without '..' chains longer than needed, else as given by the user.
  void AddInput(const std::filesystem::path& out_dir, const std::filesystem::path& input,
                const std::string& role);
  // The file with `role`, or throws Error naming the manifest.
  const ManifestFile& File(const std::string& role, const std::filesystem::path& manifest) const;
};

Json ManifestToJson(const Manifest& manifest);
// Parses and checks the common fields: `format` must equal `expected_format` and `version`
// must be one of `supported_versions`.
Manifest ManifestFromJson(const Json& json, const std::filesystem::path& name,
                          const std::string& expected_format,
                          const std::vector<int>& supported_versions);

// Writes DIR/manifest.json atomically (2-space indented, trailing newline). The hook set by
// SetBeforeManifestWrite runs first; if it throws, no manifest is written.
void WriteManifest(const std::filesystem::path& dir, const Manifest& manifest);
// Sets (or, with an empty function, clears) a process-wide hook WriteManifest calls with DIR just
// before writing DIR/manifest.json. cli::Tool uses it to write the tool's resources.json first,
// so that the manifest is the last file of a stage and a failed write leaves no manifest.
void SetBeforeManifestWrite(std::function<void(const std::filesystem::path& dir)> hook);
// Reads DIR/manifest.json (or a manifest file path) and checks format and version.
Manifest ReadManifest(const std::filesystem::path& dir_or_file, const std::string& expected_format,
                      const std::vector<int>& supported_versions);
// The `format` a folder's manifest.json names, or "" when the folder has no manifest or the
// manifest names none (for tools that accept several kinds of folder).
std::string ManifestFormatOf(const std::filesystem::path& dir);
// The folder a manifest path or folder path denotes.
std::filesystem::path ManifestDir(const std::filesystem::path& dir_or_file);

// Parses JSON text, turning parse errors into Error "FILE: offset N: …".
Json ParseJson(const std::string& text, const std::filesystem::path& name);
Json ReadJsonFile(const std::filesystem::path& path);
// Writes JSON atomically with 2-space indentation and a trailing newline.
void WriteJsonFile(const std::filesystem::path& path, const Json& json);

// Typed field access with errors naming the file and the JSON pointer of the field.
double JsonNumber(const Json& json, const char* key, const std::filesystem::path& file,
                  const std::string& where = "");
int64_t JsonInteger(const Json& json, const char* key, const std::filesystem::path& file,
                    const std::string& where = "");
std::string JsonString(const Json& json, const char* key, const std::filesystem::path& file,
                       const std::string& where = "");
const Json& JsonObject(const Json& json, const char* key, const std::filesystem::path& file,
                       const std::string& where = "");
const Json& JsonArray(const Json& json, const char* key, const std::filesystem::path& file,
                      const std::string& where = "");

}  // namespace strata
