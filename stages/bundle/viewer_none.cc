// Built instead of viewer_embed.cc when the viewer page could not be built (no node or
// viewer/node_modules at configure time): bundles then ship no viewer.
#include "stages/bundle/viewer_files.h"

namespace strata::bundle {

const std::vector<EmbeddedFile>& ViewerFiles() {
  static const std::vector<EmbeddedFile> kNone;
  return kNone;
}

}  // namespace strata::bundle
