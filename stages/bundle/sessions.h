#pragma once
// The sessions of a multi-session bundle (pipelines/sessions.mk): the manifest's "sessions"
// list, the aligned sessions of a joint graph, and the reuse of an earlier bundle's sessions
// (make map BASE=).
//
// Layout of a bundle of several sessions: session 0's per-log work in work/, session k's in
// sessions/<k>/work (k >= 1), the joint stages in joint/; a session strata-align left
// unaligned has its own bundle in sessions/<k>/.
#include <filesystem>
#include <string>
#include <vector>

#include "common/manifest.h"

namespace strata::bundle {

struct SessionSource {
  std::filesystem::path log;   // the session's strata log folder
  std::filesystem::path work;  // its per-log work folder (its front end through optimize)
};

// Session k's folder inside a bundle: "work" for 0, "sessions/<k>/work" after.
std::filesystem::path SessionWorkDir(size_t session);
// The folder of an unaligned session's own bundle: "sessions/<k>".
std::filesystem::path SessionMapDir(size_t session);

// The manifest's "sessions": per session its log (path from `out`, SHA-256 of its manifest,
// name, source), time span and frames (read from the log's streams), its work folder, and how
// it was aligned from align.json (strata.align v1, listed with role "align" in `align_dir`'s
// manifest): the map frame, the transform found with its covariance and support, or "not
// aligned" with strata-align's reason and the folder of its own map (which must hold a bundle).
// Throws Error when align.json's sessions do not match `sessions` (count, log SHA-256).
Json SessionsJson(const std::vector<SessionSource>& sessions,
                  const std::filesystem::path& align_dir, const std::filesystem::path& out);

// `strata-bundle aligned ALIGN_DIR`: the indices of the sessions align.json says are aligned.
std::vector<int64_t> AlignedSessions(const std::filesystem::path& align_dir);

// `strata-bundle reuse BASE --out OUT`: checks every stage folder of BASE's sessions (each
// listed file and each input against the SHA-256 its manifest records; the log's own sources,
// e.g. the raw log it was imported from, are checked when present), then hard-links (or copies,
// across file systems) BASE's session folders into OUT, unless OUT is BASE. Returns each
// session's log folder as OUT's manifests reach it, in session order. Throws Error naming the
// file that does not match its manifest, before anything is linked.
std::vector<std::filesystem::path> ReuseSessions(const std::filesystem::path& base,
                                                 const std::filesystem::path& out);

}  // namespace strata::bundle
