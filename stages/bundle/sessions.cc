#include "stages/bundle/sessions.h"

#include <algorithm>
#include <limits>

#include "common/error.h"
#include "common/file_io.h"
#include "formats/log/log.h"

namespace strata::bundle {
namespace fs = std::filesystem;

namespace {

constexpr const char* kAlignFormat = "strata.align";
constexpr int kAlignVersion = 1;
constexpr const char* kAlignRole = "align";

fs::path Absolute(const fs::path& p) { return fs::weakly_canonical(fs::absolute(p)); }

std::string RelativeTo(const fs::path& path, const fs::path& dir) {
  return Absolute(path).lexically_relative(Absolute(dir)).generic_string();
}

// align.json of a joint graph folder, its SHA-256 checked against the folder's manifest.
Json ReadAlign(const fs::path& align_dir, fs::path* path_out) {
  const fs::path manifest_path = ManifestDir(align_dir) / "manifest.json";
  const Manifest m = ReadManifest(manifest_path, "strata.posegraph", {1});
  const ManifestFile& f = m.File(kAlignRole, manifest_path);
  const fs::path path = ResolveInside(ManifestDir(align_dir), f.path, manifest_path);
  if (Sha256OfFile(path) != f.sha256) {
    throw ErrorInFile(path, "SHA-256 differs from " + manifest_path.string() +
                                ": the file changed after strata-align wrote it");
  }
  Json audit = ReadJsonFile(path);
  if (JsonString(audit, "format", path) != kAlignFormat) {
    throw ErrorInFile(path, std::string("format is not ") + kAlignFormat);
  }
  const int64_t version = JsonInteger(audit, "version", path);
  if (version != kAlignVersion) {
    throw ErrorInFile(path, "version " + std::to_string(version) + " of " + kAlignFormat +
                                " is not supported (this build reads version " +
                                std::to_string(kAlignVersion) + ")");
  }
  JsonArray(audit, "sessions", path);
  *path_out = path;
  return audit;
}

// Time span and frame counts of a log, from its streams (the manifest's counts are informative).
Json LogJson(const fs::path& log_dir, const fs::path& out) {
  const log::LogReader reader(log_dir);
  const log::LogInfo& info = reader.info();
  double first = std::numeric_limits<double>::infinity();
  double last = -first;
  auto span = [&](double stamp) {
    first = std::min(first, stamp);
    last = std::max(last, stamp);
  };
  size_t scans = 0, rgbd = 0, odometry = 0;
  if (info.laser) {
    const auto s = reader.ReadScans();
    scans = s.size();
    if (!s.empty()) span(s.front().stamp), span(s.back().stamp);
  }
  if (info.camera) {
    const auto f = reader.ReadRgbdIndex();
    rgbd = f.size();
    if (!f.empty()) span(f.front().stamp), span(f.back().stamp);
  }
  if (info.has_odometry) {
    const auto o = reader.ReadOdometry();
    odometry = o.size();
    if (!o.empty()) span(o.front().stamp), span(o.back().stamp);
  }
  Json j = {{"log", RelativeTo(log_dir, out)},
            {"log_sha256", Sha256OfFile(reader.manifest_path())},
            {"name", info.name},
            {"source", info.source},
            {"frames", {{"scans", scans}, {"rgbd_frames", rgbd}, {"odometry", odometry}}}};
  if (std::isfinite(first)) {
    j["time_span_s"] = {first, last};
    j["duration_s"] = last - first;
  }
  return j;
}

// The checked manifest of a stage folder of BASE: every file it lists and every input it
// names has the SHA-256 it records. The log's own sources (the world a simulated log came from,
// the raw log it was imported from) are checked when present: reuse needs the log, not them.
void VerifyStage(const fs::path& dir) {
  const fs::path manifest_path = dir / "manifest.json";
  const Json m = ReadJsonFile(manifest_path);
  const std::string format = JsonString(m, "format", manifest_path);
  JsonInteger(m, "version", manifest_path);
  for (const char* key : {"files", "inputs"}) {
    if (!m.contains(key)) continue;
    const Json& list = JsonArray(m, key, manifest_path);
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string where = std::string("/") + key + "/" + std::to_string(i);
      const std::string rel = JsonString(list[i], "path", manifest_path, where);
      const std::string expected = JsonString(list[i], "sha256", manifest_path, where);
      const fs::path path = (dir / rel).lexically_normal();
      const bool input = std::string(key) == "inputs";
      if (!fs::is_regular_file(path)) {
        if (input && format == "strata.log") continue;
        throw ErrorInFile(path, std::string(input ? "an input of " : "listed in ") +
                                    manifest_path.string() + " but missing: BASE is incomplete");
      }
      if (Sha256OfFile(path) != expected) {
        throw ErrorInFile(path, "SHA-256 differs from the one " + manifest_path.string() +
                                    " records: " +
                                    (input ? "the input changed after the stage read it"
                                           : "the file changed after the stage wrote it") +
                                    "; BASE's work cannot be reused (make map it again)");
      }
    }
  }
}

// Every stage folder directly inside a session's work folder, checked, in name order.
void VerifyWork(const fs::path& work) {
  std::vector<fs::path> stages;
  for (const auto& entry : fs::directory_iterator(work)) {
    if (entry.is_directory() && fs::is_regular_file(entry.path() / "manifest.json")) {
      stages.push_back(entry.path());
    }
  }
  std::sort(stages.begin(), stages.end());
  if (stages.empty()) throw ErrorInFile(work, "holds no stage folder: nothing to reuse");
  for (const fs::path& stage : stages) VerifyStage(stage);
}

// The log a session's front end read: the input with role "log" of its match stage.
fs::path LogOfWork(const fs::path& work) {
  const fs::path manifest_path = work / "match" / "manifest.json";
  if (!fs::is_regular_file(manifest_path)) {
    throw ErrorInFile(work, "has no match/manifest.json: not the work folder of a laser session");
  }
  const Json m = ReadJsonFile(manifest_path);
  const Json& inputs = JsonArray(m, "inputs", manifest_path);
  for (size_t i = 0; i < inputs.size(); ++i) {
    const std::string where = "/inputs/" + std::to_string(i);
    if (JsonString(inputs[i], "role", manifest_path, where) != "log") continue;
    const fs::path path =
        (work / "match" / JsonString(inputs[i], "path", manifest_path, where)).lexically_normal();
    return path.parent_path();
  }
  throw ErrorInFile(manifest_path, "lists no input with role \"log\"");
}

// Hard links of every file of `from` under `to` (copies where linking fails, e.g. across file
// systems); a file already linked is left as it is.
void LinkTree(const fs::path& from, const fs::path& to) {
  fs::create_directories(to);
  for (auto it = fs::recursive_directory_iterator(from); it != fs::recursive_directory_iterator();
       ++it) {
    const fs::path target = to / fs::relative(it->path(), from);
    if (it->is_directory()) {
      fs::create_directories(target);
      continue;
    }
    if (!it->is_regular_file()) continue;
    if (fs::exists(target)) {
      if (fs::equivalent(target, it->path())) continue;
      fs::remove(target);
    }
    std::error_code ec;
    fs::create_hard_link(it->path(), target, ec);
    if (ec) fs::copy_file(it->path(), target);
  }
}

}  // namespace

fs::path SessionWorkDir(size_t session) {
  return session == 0 ? fs::path("work") : SessionMapDir(session) / "work";
}

fs::path SessionMapDir(size_t session) { return fs::path("sessions") / std::to_string(session); }

Json SessionsJson(const std::vector<SessionSource>& sessions, const fs::path& align_dir,
                  const fs::path& out) {
  fs::path align_path;
  const Json audit = ReadAlign(align_dir, &align_path);
  const Json& aligned = audit["sessions"];
  if (aligned.size() != sessions.size()) {
    throw ErrorInFile(align_path, "lists " + std::to_string(aligned.size()) + " sessions, " +
                                      std::to_string(sessions.size()) + " were given");
  }
  Json list = Json::array();
  for (size_t k = 0; k < sessions.size(); ++k) {
    const std::string where = "/sessions/" + std::to_string(k);
    const Json& a = aligned[k];
    Json s = LogJson(sessions[k].log, out);
    if (JsonInteger(a, "index", align_path, where) != static_cast<int64_t>(k) ||
        JsonString(a, "log_sha256", align_path, where) != s["log_sha256"].get<std::string>()) {
      throw ErrorInFile(align_path, where + " is not the session of " + sessions[k].log.string() +
                                        " (index or log SHA-256 differ)");
    }
    s["session"] = k;
    s["work"] = RelativeTo(sessions[k].work, out);
    s["graph_sha256"] = JsonString(a, "graph_sha256", align_path, where);
    const bool is_aligned =
        a.contains("aligned") && a["aligned"].is_boolean() && a["aligned"].get<bool>();
    s["aligned"] = is_aligned;
    s["reason"] = JsonString(a, "reason", align_path, where);
    if (is_aligned) {
      s["alignment"] = k == 0 ? "the map frame (the first session)"
                              : "strata-align: global search of its submaps over the earlier "
                                "sessions' map, verified by the submaps' agreement";
      for (const char* key : {"map_from_session", "covariance", "support", "inter_session_edges"}) {
        if (a.contains(key)) s[key] = a[key];
      }
      s["map"] = ".";
    } else {
      // Its own map, never mixed into the joint layers.
      const fs::path map = out / SessionMapDir(k);
      if (!fs::is_regular_file(map / "manifest.json")) {
        throw ErrorInFile(map, "holds no bundle: session " + std::to_string(k) +
                                   " is not aligned and needs its own map there");
      }
      s["alignment"] = "not aligned";
      s["map"] = SessionMapDir(k).generic_string();
      s["map_manifest_sha256"] = Sha256OfFile(map / "manifest.json");
    }
    list.push_back(std::move(s));
  }
  return list;
}

std::vector<int64_t> AlignedSessions(const fs::path& align_dir) {
  fs::path path;
  const Json audit = ReadAlign(align_dir, &path);
  std::vector<int64_t> out;
  for (size_t k = 0; k < audit["sessions"].size(); ++k) {
    const Json& s = audit["sessions"][k];
    const std::string where = "/sessions/" + std::to_string(k);
    if (!s.contains("aligned") || !s["aligned"].is_boolean()) {
      throw ErrorInFile(path, where + "/aligned: expected true or false");
    }
    if (s["aligned"].get<bool>()) out.push_back(JsonInteger(s, "index", path, where));
  }
  return out;
}

std::vector<fs::path> ReuseSessions(const fs::path& base, const fs::path& out) {
  const fs::path base_manifest = base / "manifest.json";
  if (!fs::is_regular_file(base_manifest)) {
    throw ErrorInFile(base, "no manifest.json: BASE= must name a bundle make map wrote");
  }
  const Json bm = ReadJsonFile(base_manifest);
  if (JsonString(bm, "format", base_manifest) != "strata.bundle" ||
      JsonInteger(bm, "version", base_manifest) != 1) {
    throw ErrorInFile(base_manifest, "not a strata.bundle version 1 manifest");
  }
  const size_t count =
      bm.contains("sessions") ? JsonArray(bm, "sessions", base_manifest).size() : size_t{1};
  std::vector<fs::path> base_logs;
  for (size_t k = 0; k < count; ++k) {
    const fs::path work = base / SessionWorkDir(k);
    if (!fs::is_directory(work)) {
      throw ErrorInFile(work, "missing: session " + std::to_string(k) + "'s work cannot be reused");
    }
    VerifyWork(work);
    const fs::path log = LogOfWork(work);
    if (!fs::is_regular_file(log / "manifest.json")) {
      throw ErrorInFile(log, "session " + std::to_string(k) + "'s log, named by " +
                                 (work / "match/manifest.json").string() + ", is missing");
    }
    // A log outside the work folder (DATA was a strata log folder) is checked too.
    const std::string rel = RelativeTo(log, work);
    if (rel.rfind("..", 0) == 0) VerifyStage(log);
    base_logs.push_back(log);
  }
  const bool in_place = fs::exists(out) && fs::equivalent(base, out);
  std::vector<fs::path> logs;
  for (size_t k = 0; k < count; ++k) {
    const fs::path from = base / (k == 0 ? SessionWorkDir(0) : SessionMapDir(k));
    const fs::path to = out / (k == 0 ? SessionWorkDir(0) : SessionMapDir(k));
    if (!in_place) LinkTree(from, to);
    // The log as OUT's manifests reach it: a log outside BASE is named by relative paths, which
    // must still lead to it from OUT.
    const fs::path log = LogOfWork(out / SessionWorkDir(k));
    if (!fs::is_regular_file(log / "manifest.json") ||
        Sha256OfFile(log / "manifest.json") != Sha256OfFile(base_logs[k] / "manifest.json")) {
      throw ErrorInFile(out / SessionWorkDir(k) / "match/manifest.json",
                        "names session " + std::to_string(k) + "'s log by a path relative to " +
                            "BASE that leads elsewhere from OUT (" + log.string() +
                            "): put OUT beside BASE");
    }
    logs.push_back(log);
  }
  return logs;
}

}  // namespace strata::bundle
