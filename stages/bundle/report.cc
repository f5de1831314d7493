// report.html: what a person looks at instead of reading JSON — the preview, the metrics and
// the timings. It holds wall times, so it is outside the byte-identical promise.
#include <cmath>
#include <cstdio>
#include <sstream>

#include "common/file_io.h"
#include "stages/bundle/layers_view.h"

namespace strata::bundle {

namespace {

std::string Escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// Numbers as people read them: integers as they are, others to 4 significant digits (0.03855,
// 12.35), not the shortest round-trip text (0.038550999999999995).
std::string Number(double v, const char* format = "%.4g") {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, v);
  return buffer;
}

std::string Cell(const Json& v) {
  if (v.is_number_float()) return Number(v.get<double>());
  if (v.is_string()) return Escape(v.get<std::string>());
  if (v.is_object()) {
    std::string out;
    for (const auto& [key, value] : v.items()) {
      out += (out.empty() ? "" : ", ") + Escape(key) + " " + Cell(value);
    }
    return out;
  }
  return Escape(v.dump());
}

// A resources.json figure printed with `format` ("?" when the stage did not record it).
std::string Resource(const Json& r, const char* key, const char* format) {
  return r.contains(key) && r[key].is_number() ? Number(r[key].get<double>(), format) : "?";
}

// The change layer: what changed between the sessions, region by region.
void ChangesSection(const changes::ChangeSet& set, std::ostringstream& html) {
  int appeared = 0;
  for (const changes::Region& r : set.regions) appeared += r.kind == changes::Kind::kAppeared;
  html << "<h2>Changes between sessions</h2>\n<p>" << set.sessions.size()
       << " sessions compared on their common grid: " << set.regions.size() << " regions, "
       << appeared << " appeared (free in the earlier session, occupied in the later: drawn "
       << "orange) and " << set.regions.size() - appeared
       << " disappeared (occupied, then free: violet), on the preview and in the 3D scene (layer "
          "\"Changes between sessions\"). Cells known in at least two sessions: "
       << set.counts.compared << "; flipped between two sessions: " << set.counts.flipped
       << "; of those away from the other session's obstacles: " << set.counts.beyond_tolerance
       << "; in regions above the minimum area: " << set.counts.in_regions
       << ". Unknown cells are never taken for free. Thresholds: " << Cell(set.thresholds)
       << ".</p>\n";
  if (set.regions.empty()) {
    html << "<p>No change above the thresholds.</p>\n";
    return;
  }
  html << "<table><tr><th>region</th><th>kind</th><th>sessions</th><th>area (m&sup2;)</th>"
          "<th>cells</th><th>centroid (m)</th><th>box (m)</th></tr>\n";
  for (size_t i = 0; i < set.regions.size(); ++i) {
    const changes::Region& r = set.regions[i];
    html << "<tr><td>" << i + 1 << "</td><td>" << changes::KindName(r.kind) << "</td><td>"
         << r.from_session << " &rarr; " << r.to_session << "</td><td>" << Number(r.area_m2, "%.3f")
         << "</td><td>" << r.cells << "</td><td>(" << Number(r.centroid_m.x(), "%.2f") << ", "
         << Number(r.centroid_m.y(), "%.2f") << ")</td><td>(" << Number(r.bbox_min_m.x(), "%.2f")
         << ", " << Number(r.bbox_min_m.y(), "%.2f") << ") &ndash; ("
         << Number(r.bbox_max_m.x(), "%.2f") << ", " << Number(r.bbox_max_m.y(), "%.2f")
         << ")</td></tr>\n";
  }
  html << "</table>\n";
}

}  // namespace

void WriteReport(const LayersView& view, const Options& options, const Json& metrics,
                 const Json& resources, const std::filesystem::path& dir) {
  std::ostringstream html;
  const std::string name = options.name;
  html
      << "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>Strata map "
      << Escape(name) << "</title>\n<style>body{font-family:sans-serif;margin:2em;max-width:1400px}"
      << "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:4px 10px;"
      << "text-align:left}img{max-width:100%;border:1px solid #888}</style></head><body>\n";
  html << "<h1>Strata map: " << Escape(name) << "</h1>\n";
  html << "<p>Grid with the optimised trajectory (blue), loop closures (yellow) and semantic "
          "markers "
          "(magenta); right: the point cloud seen from above. The 3D scene: <a href=\"index.html\">"
          "index.html</a>, the viewer shipped in this folder (serve the folder over HTTP, e.g. "
          "<code>python3 -m http.server -b 127.0.0.1 -d BUNDLE</code>), or <code>map.glb</code> "
          "in any glTF viewer.</p>\n<img src=\"preview.png\" alt=\"map preview\">\n";
  html << "<h2>Contents</h2>\n<table><tr><th>layer</th><th>count</th></tr>\n";
  if (view.grid) {
    html << "<tr><td>grid</td><td>" << view.grid->width << " x " << view.grid->height
         << " cells at " << Number(view.grid->resolution_m) << " m</td></tr>\n";
  }
  html << "<tr><td>trajectory</td><td>" << view.trajectory.size() << " poses</td></tr>\n";
  for (const auto& [k, t] : view.session_trajectories) {
    html << "<tr><td>trajectory of session " << k << " (drawn in its own colour)</td><td>"
         << t.size() << " poses</td></tr>\n";
  }
  if (metrics.contains("loops")) {
    html << "<tr><td>loop closures (loops.json)</td><td>" << Cell(metrics["loops"]["accepted"])
         << " accepted of " << Cell(metrics["loops"]["candidates"]) << " candidates</td></tr>\n";
  }
  html << "<tr><td>graph edges between non-consecutive keyframes (drawn in yellow: loop "
          "closures, and visual edges merged into the laser graph)</td><td>"
       << view.loop_closures.size() << "</td></tr>\n";
  html << "<tr><td>cloud</td><td>" << view.points.size() << " points</td></tr>\n";
  html << "<tr><td>markers</td><td>";
  for (const markers::Marker& m : view.markers.markers) html << Escape(m.name) << " ";
  html << "</td></tr>\n</table>\n";
  if (view.changes) ChangesSection(*view.changes, html);
  if (!metrics.empty()) {
    html << "<h2>Metrics</h2>\n<table><tr><th>metric</th><th>value</th></tr>\n";
    for (const auto& [key, value] : metrics.items()) {
      html << "<tr><td>" << Escape(key) << "</td><td>" << Cell(value) << "</td></tr>\n";
    }
    html << "</table>\n";
  }
  html << "<h2>Timings</h2>\n<p>Every stage that ran for this bundle, in pipeline order "
          "(strata-bundle itself is still running as this page is written).</p>\n"
          "<table><tr><th>tool</th><th>wall (s)</th><th>CPU (s)</th>"
          "<th>peak memory (MiB)</th></tr>\n";
  for (const Json& r : resources) {
    html << "<tr><td>" << Cell(r.value("tool", Json("?"))) << "</td><td>"
         << Resource(r, "wall_s", "%.2f") << "</td><td>" << Resource(r, "cpu_s", "%.2f")
         << "</td><td>" << Resource(r, "peak_rss_mib", "%.0f") << "</td></tr>\n";
  }
  html << "</table>\n</body></html>\n";
  WriteFileAtomic(dir / "report.html", html.str());
}

}  // namespace strata::bundle
