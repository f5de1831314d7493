#pragma once
// align.json (strata.align v1, spec: stages/align/README.md): the sessions, how each was placed
// in the map frame (or why not), and every candidate with why it was accepted or rejected.
#include <vector>

#include "common/manifest.h"
#include "stages/align/align.h"
#include "stages/align/session.h"

namespace strata::align {

// `inputs` holds, per session, its log then its graph manifest as Manifest::AddInput recorded
// them (paths relative to the output folder, SHA-256).
Json AuditJson(const Options& options, const Result& result, const std::vector<Session>& sessions,
               const std::vector<ManifestFile>& inputs);

}  // namespace strata::align
