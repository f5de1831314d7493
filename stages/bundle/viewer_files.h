#pragma once
// The viewer page (viewer/: index.html, viewer.css, viewer.js with three.js bundled by esbuild),
// compiled into strata-bundle so that every bundle carries a viewer that opens its own map.glb
// and fetches nothing else. Empty when the build had no node/viewer/node_modules (the page was
// not built); the bundle then says so and ships no viewer.
#include <string_view>
#include <vector>

namespace strata::bundle {

struct EmbeddedFile {
  const char* name;        // file name in the bundle, e.g. "index.html"
  std::string_view bytes;  // its content, byte for byte as viewer/build.mjs wrote it
};

// The page's files, index.html first; empty without a built viewer.
const std::vector<EmbeddedFile>& ViewerFiles();

}  // namespace strata::bundle
