// The built viewer page (STRATA_VIEWER_OUT, viewer/CMakeLists.txt) embedded with the assembler's
// .incbin, so the bytes are exactly the files' (no generated source, no copy at run time). The
// object is rebuilt when the page changes (OBJECT_DEPENDS in stages/bundle/CMakeLists.txt).
#include "stages/bundle/viewer_files.h"

#ifndef STRATA_VIEWER_OUT
#error "STRATA_VIEWER_OUT (the folder of the built viewer page) must be defined"
#endif

#define STRATA_EMBED(symbol, file)                                                                 \
  __asm__(".section .rodata\n.balign 16\n.global " #symbol "_begin\n" #symbol                      \
          "_begin:\n.incbin \"" STRATA_VIEWER_OUT "/" file "\"\n.global " #symbol "_end\n" #symbol \
          "_end:\n.byte 0\n.previous\n")

STRATA_EMBED(strata_viewer_index_html, "index.html");
STRATA_EMBED(strata_viewer_viewer_css, "viewer.css");
STRATA_EMBED(strata_viewer_viewer_js, "viewer.js");

extern "C" {
extern const char strata_viewer_index_html_begin[], strata_viewer_index_html_end[];
extern const char strata_viewer_viewer_css_begin[], strata_viewer_viewer_css_end[];
extern const char strata_viewer_viewer_js_begin[], strata_viewer_viewer_js_end[];
}

namespace strata::bundle {
namespace {
std::string_view Bytes(const char* begin, const char* end) {
  return {begin, static_cast<size_t>(end - begin)};
}
}  // namespace

const std::vector<EmbeddedFile>& ViewerFiles() {
  static const std::vector<EmbeddedFile> kFiles = {
      {"index.html", Bytes(strata_viewer_index_html_begin, strata_viewer_index_html_end)},
      {"viewer.css", Bytes(strata_viewer_viewer_css_begin, strata_viewer_viewer_css_end)},
      {"viewer.js", Bytes(strata_viewer_viewer_js_begin, strata_viewer_viewer_js_end)},
  };
  return kFiles;
}

}  // namespace strata::bundle
