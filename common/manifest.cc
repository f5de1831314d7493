#include "common/manifest.h"

#include <algorithm>

#include "common/error.h"
#include "common/file_io.h"

namespace strata {
namespace fs = std::filesystem;

namespace {

std::string Where(const std::string& where, const char* key) {
  return (where.empty() ? std::string("/") : where + "/") + key;
}

const Json& Field(const Json& json, const char* key, const fs::path& file,
                  const std::string& where) {
  if (!json.is_object())
    throw ErrorInFile(file, "expected an object at " + (where.empty() ? "/" : where));
  const auto it = json.find(key);
  if (it == json.end()) throw ErrorInFile(file, "missing field " + Where(where, key));
  return *it;
}

Json FilesToJson(const std::vector<ManifestFile>& files) {
  Json array = Json::array();
  for (const ManifestFile& f : files) {
    array.push_back({{"role", f.role}, {"path", f.path}, {"sha256", f.sha256}});
  }
  return array;
}

std::vector<ManifestFile> FilesFromJson(const Json& json, const char* key, const fs::path& name) {
  std::vector<ManifestFile> files;
  if (!json.contains(key)) return files;
  const Json& array = JsonArray(json, key, name);
  for (size_t i = 0; i < array.size(); ++i) {
    const std::string where = std::string("/") + key + "/" + std::to_string(i);
    ManifestFile f;
    f.role = JsonString(array[i], "role", name, where);
    f.path = JsonString(array[i], "path", name, where);
    f.sha256 = JsonString(array[i], "sha256", name, where);
    files.push_back(std::move(f));
  }
  return files;
}

}  // namespace

void Manifest::AddFile(const fs::path& dir, const std::string& role,
                       const std::string& relative_path) {
  files.push_back({role, relative_path, Sha256OfFile(dir / relative_path)});
}

void Manifest::AddInput(const fs::path& out_dir, const fs::path& input, const std::string& role) {
  const fs::path absolute_input = fs::weakly_canonical(fs::absolute(input));
  const fs::path absolute_out = fs::weakly_canonical(fs::absolute(out_dir));
  // Relative to the output folder so that a bundle can be moved as a whole; never absolute, so
  // two runs on the same inputs write the same bytes.
  const std::string path = absolute_input.lexically_relative(absolute_out).generic_string();
  inputs.push_back({role, path, Sha256OfFile(input)});
}

const ManifestFile& Manifest::File(const std::string& role, const fs::path& manifest) const {
  const auto it = std::find_if(files.begin(), files.end(),
                               [&](const ManifestFile& f) { return f.role == role; });
  if (it == files.end()) throw ErrorInFile(manifest, "no file with role '" + role + "'");
  return *it;
}

Json ManifestToJson(const Manifest& m) {
  Json json = Json::object();
  json["format"] = m.format;
  json["version"] = m.version;
  json["producer"] = {{"tool", m.tool}, {"version", m.tool_version}};
  json["inputs"] = FilesToJson(m.inputs);
  json["options"] = m.options;
  json["units"] = m.units;
  json["frames"] = m.frames;
  json["files"] = FilesToJson(m.files);
  for (const auto& [key, value] : m.extra.items()) json[key] = value;
  return json;
}

Manifest ManifestFromJson(const Json& json, const fs::path& name,
                          const std::string& expected_format,
                          const std::vector<int>& supported_versions) {
  Manifest m;
  m.format = JsonString(json, "format", name);
  if (m.format != expected_format) {
    throw ErrorInFile(name, "format is '" + m.format + "', expected '" + expected_format + "'");
  }
  m.version = static_cast<int>(JsonInteger(json, "version", name));
  if (std::find(supported_versions.begin(), supported_versions.end(), m.version) ==
      supported_versions.end()) {
    std::string known;
    for (int v : supported_versions) known += (known.empty() ? "" : ", ") + std::to_string(v);
    throw ErrorInFile(name, m.format + " version " + std::to_string(m.version) +
                                " is not supported (this build reads version " + known + ")");
  }
  if (json.contains("producer")) {
    const Json& producer = JsonObject(json, "producer", name);
    m.tool = JsonString(producer, "tool", name, "/producer");
    m.tool_version = JsonString(producer, "version", name, "/producer");
  }
  m.inputs = FilesFromJson(json, "inputs", name);
  m.files = FilesFromJson(json, "files", name);
  if (json.contains("options")) m.options = JsonObject(json, "options", name);
  if (json.contains("units")) m.units = JsonObject(json, "units", name);
  if (json.contains("frames")) m.frames = JsonObject(json, "frames", name);
  static const char* kCommon[] = {"format",  "version", "producer", "inputs",
                                  "options", "units",   "frames",   "files"};
  for (const auto& [key, value] : json.items()) {
    if (std::find(std::begin(kCommon), std::end(kCommon), key) == std::end(kCommon)) {
      m.extra[key] = value;
    }
  }
  for (const ManifestFile& f : m.files) ResolveInside(name.parent_path(), f.path, name);
  return m;
}

fs::path ManifestDir(const fs::path& dir_or_file) {
  std::error_code ec;
  return fs::is_directory(dir_or_file, ec) ? dir_or_file : dir_or_file.parent_path();
}

namespace {
std::function<void(const fs::path&)>& BeforeManifestWrite() {
  static std::function<void(const fs::path&)> hook;
  return hook;
}
}  // namespace

void SetBeforeManifestWrite(std::function<void(const fs::path& dir)> hook) {
  BeforeManifestWrite() = std::move(hook);
}

void WriteManifest(const fs::path& dir, const Manifest& manifest) {
  const Json json = ManifestToJson(manifest);
  if (BeforeManifestWrite()) BeforeManifestWrite()(dir);
  WriteJsonFile(dir / "manifest.json", json);
}

Manifest ReadManifest(const fs::path& dir_or_file, const std::string& expected_format,
                      const std::vector<int>& supported_versions) {
  std::error_code ec;
  const fs::path file =
      fs::is_directory(dir_or_file, ec) ? dir_or_file / "manifest.json" : dir_or_file;
  return ManifestFromJson(ReadJsonFile(file), file, expected_format, supported_versions);
}

std::string ManifestFormatOf(const fs::path& dir) {
  std::error_code ec;
  const fs::path file = dir / "manifest.json";
  if (!fs::is_regular_file(file, ec)) return "";
  const Json json = ReadJsonFile(file);
  const auto it = json.is_object() ? json.find("format") : json.end();
  return it != json.end() && it->is_string() ? it->get<std::string>() : "";
}

Json ParseJson(const std::string& text, const fs::path& name) {
  try {
    return Json::parse(text);
  } catch (const Json::parse_error& e) {
    throw ErrorAtOffset(name, e.byte, std::string("invalid JSON: ") + e.what());
  } catch (const Json::exception& e) {
    // Not a syntax error but still bad input, e.g. out_of_range 406 for a number like 1e999.
    throw ErrorInFile(name, std::string("invalid JSON: ") + e.what());
  }
}

Json ReadJsonFile(const fs::path& path) {
  return ParseJson(ReadFileText(path, uint64_t{256} << 20), path);
}

void WriteJsonFile(const fs::path& path, const Json& json) {
  WriteFileAtomic(path, json.dump(2) + "\n");
}

double JsonNumber(const Json& json, const char* key, const fs::path& file,
                  const std::string& where) {
  const Json& v = Field(json, key, file, where);
  if (!v.is_number()) throw ErrorInFile(file, Where(where, key) + " must be a number");
  return v.get<double>();
}

int64_t JsonInteger(const Json& json, const char* key, const fs::path& file,
                    const std::string& where) {
  const Json& v = Field(json, key, file, where);
  if (!v.is_number_integer()) throw ErrorInFile(file, Where(where, key) + " must be an integer");
  return v.get<int64_t>();
}

std::string JsonString(const Json& json, const char* key, const fs::path& file,
                       const std::string& where) {
  const Json& v = Field(json, key, file, where);
  if (!v.is_string()) throw ErrorInFile(file, Where(where, key) + " must be a string");
  return v.get<std::string>();
}

const Json& JsonObject(const Json& json, const char* key, const fs::path& file,
                       const std::string& where) {
  const Json& v = Field(json, key, file, where);
  if (!v.is_object()) throw ErrorInFile(file, Where(where, key) + " must be an object");
  return v;
}

const Json& JsonArray(const Json& json, const char* key, const fs::path& file,
                      const std::string& where) {
  const Json& v = Field(json, key, file, where);
  if (!v.is_array()) throw ErrorInFile(file, Where(where, key) + " must be an array");
  return v;
}

}  // namespace strata
