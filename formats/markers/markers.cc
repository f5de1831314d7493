#include "formats/markers/markers.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>

#include "common/error.h"
#include "common/manifest.h"

namespace strata::markers {
namespace fs = std::filesystem;

namespace {

constexpr int64_t kMaxObservations = int64_t{1} << 30;

std::string Lower(const std::string& s) {
  std::string out = s;
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

bool BadName(const std::string& s) {
  return s.empty() || std::isspace(static_cast<unsigned char>(s.front())) ||
         std::isspace(static_cast<unsigned char>(s.back()));
}

// The checks shared by reader and writer. `fail(where, what)` throws.
template <typename Fail>
void Check(const MarkerSet& set, const Fail& fail) {
  if (BadName(set.frame)) fail("/frame", "must be a non-empty frame name");
  std::map<std::string, std::string> seen;  // lower-case name -> where it was first used
  auto claim = [&](const std::string& name, const std::string& where) {
    const auto [it, inserted] = seen.emplace(Lower(name), where);
    if (!inserted) fail(where, "name '" + name + "' is already used at " + it->second);
  };
  for (size_t i = 0; i < set.markers.size(); ++i) {
    const Marker& m = set.markers[i];
    const std::string w = "/markers/" + std::to_string(i);
    if (BadName(m.name)) fail(w + "/name", "must be non-empty, without leading or trailing spaces");
    claim(m.name, w + "/name");
    if (!m.position.allFinite()) fail(w + "/position", "must hold 3 finite numbers");
    if (!std::isfinite(m.spread_m) || m.spread_m < 0) fail(w + "/spread_m", "must be >= 0");
    if (m.observations < 0) fail(w + "/observations", "must be >= 0");
    for (size_t k = 0; k < m.keyframes.size(); ++k) {
      if (m.keyframes[k] < 0) fail(w + "/keyframes/" + std::to_string(k), "must be >= 0");
    }
    for (size_t a = 0; a < m.aliases.size(); ++a) {
      const std::string wa = w + "/aliases/" + std::to_string(a);
      if (BadName(m.aliases[a])) fail(wa, "must be non-empty, without leading or trailing spaces");
      claim(m.aliases[a], wa);
    }
    if (m.grid_pixel && (m.grid_pixel->x() < 0 || m.grid_pixel->y() < 0)) {
      fail(w + "/grid_pixel", "must be (column, row) >= 0");
    }
  }
}

}  // namespace

MarkerSet ReadMarkers(const fs::path& path) {
  const Json json = ReadJsonFile(path);
  if (!json.is_object()) throw ErrorInFile(path, "expected a JSON object");
  const std::string format = JsonString(json, "format", path);
  if (format != kFormat) {
    throw ErrorInFile(path, "format is '" + format + "', expected '" + kFormat + "'");
  }
  const int64_t version = JsonInteger(json, "version", path);
  if (version != kVersion) {
    throw ErrorInFile(path, std::string(kFormat) + " version " + std::to_string(version) +
                                " is not supported (this build reads version " +
                                std::to_string(kVersion) + ")");
  }
  MarkerSet set;
  set.frame = JsonString(json, "frame", path);
  if (json.contains("units")) {
    const Json& units = JsonObject(json, "units", path);
    if (units.contains("length") && JsonString(units, "length", path, "/units") != "m") {
      throw ErrorInFile(path, "/units/length must be \"m\"");
    }
  }
  const Json& array = JsonArray(json, "markers", path);
  for (size_t i = 0; i < array.size(); ++i) {
    const std::string w = "/markers/" + std::to_string(i);
    const Json& j = array[i];
    Marker m;
    m.name = JsonString(j, "name", path, w);
    const Json& p = JsonArray(j, "position", path, w);
    if (p.size() != 3 || !std::all_of(p.begin(), p.end(), [](const Json& x) {
          return x.is_number() && std::isfinite(x.get<double>());
        })) {
      throw ErrorInFile(path, w + "/position must hold 3 finite numbers");
    }
    m.position = {p[0].get<double>(), p[1].get<double>(), p[2].get<double>()};
    m.spread_m = JsonNumber(j, "spread_m", path, w);
    const int64_t observations = JsonInteger(j, "observations", path, w);
    if (observations < 0 || observations > kMaxObservations) {
      throw ErrorInFile(path,
                        w + "/observations must be in 0.." + std::to_string(kMaxObservations));
    }
    m.observations = static_cast<int>(observations);
    if (j.contains("keyframes")) {
      const Json& k = JsonArray(j, "keyframes", path, w);
      for (size_t n = 0; n < k.size(); ++n) {
        if (!k[n].is_number_integer()) {
          throw ErrorInFile(path, w + "/keyframes/" + std::to_string(n) + " must be an integer");
        }
        m.keyframes.push_back(k[n].get<int64_t>());
      }
    }
    if (j.contains("aliases")) {
      const Json& a = JsonArray(j, "aliases", path, w);
      for (size_t n = 0; n < a.size(); ++n) {
        if (!a[n].is_string()) {
          throw ErrorInFile(path, w + "/aliases/" + std::to_string(n) + " must be a string");
        }
        m.aliases.push_back(a[n].get<std::string>());
      }
    }
    if (j.contains("grid_pixel") && !j.at("grid_pixel").is_null()) {
      const Json& g = JsonArray(j, "grid_pixel", path, w);
      if (g.size() != 2 || !g[0].is_number_integer() || !g[1].is_number_integer() ||
          std::abs(g[0].get<int64_t>()) > (int64_t{1} << 30) ||
          std::abs(g[1].get<int64_t>()) > (int64_t{1} << 30)) {
        throw ErrorInFile(path, w + "/grid_pixel must be two integers [column, row]");
      }
      m.grid_pixel = Eigen::Vector2i(static_cast<int>(g[0].get<int64_t>()),
                                     static_cast<int>(g[1].get<int64_t>()));
    }
    set.markers.push_back(std::move(m));
  }
  Check(set, [&](const std::string& where, const std::string& what) {
    throw ErrorInFile(path, where + " " + what);
  });
  return set;
}

void WriteMarkers(const fs::path& path, const MarkerSet& set) {
  Check(set, [&](const std::string& where, const std::string& what) {
    throw Error("markers for " + path.string() + ": " + where + " " + what);
  });
  Json json = Json::object();
  json["format"] = kFormat;
  json["version"] = kVersion;
  json["frame"] = set.frame;
  json["units"] = {{"length", "m"}};
  Json array = Json::array();
  for (const Marker& m : set.markers) {
    Json j = Json::object();
    j["name"] = m.name;
    j["position"] = {m.position.x(), m.position.y(), m.position.z()};
    j["spread_m"] = m.spread_m;
    j["observations"] = m.observations;
    j["keyframes"] = m.keyframes;
    j["aliases"] = m.aliases;
    if (m.grid_pixel) j["grid_pixel"] = {m.grid_pixel->x(), m.grid_pixel->y()};
    array.push_back(std::move(j));
  }
  json["markers"] = std::move(array);
  WriteJsonFile(path, json);
}

}  // namespace strata::markers
