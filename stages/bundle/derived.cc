// The views a bundle derives from its layers: map.glb (all layers in one glTF scene) and
// preview.png (the grid with trajectory, loop closures and named markers, beside a top-down
// rendering of the cloud).
#include <algorithm>
#include <cmath>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "common/file_io.h"
#include "common/version.h"
#include "formats/gltf/gltf.h"
#include "stages/bundle/layers_view.h"

namespace strata::bundle {
namespace fs = std::filesystem;

namespace {

gltf::Scene SceneOf(const LayersView& view, const Json& metrics) {
  gltf::Scene scene;
  if (view.grid) {
    const grid::OccupancyGrid& g = *view.grid;
    scene.grid.width = g.width;
    scene.grid.height = g.height;
    scene.grid.resolution_m = g.resolution_m;
    scene.grid.origin_m = g.origin_m;
    scene.grid.rgba_or_gray.resize(g.cells.size());
    for (size_t i = 0; i < g.cells.size(); ++i)
      scene.grid.rgba_or_gray[i] = grid::TrinaryPixel(g.cells[i]);
  }
  scene.points.reserve(view.points.size());
  for (const ViewPoint& v : view.points) scene.points.push_back({v.p, v.r, v.g, v.b, v.label});
  for (const markers::Marker& m : view.markers.markers)
    scene.markers.push_back({m.name, m.position});
  for (const trajectory::StampedPose& p : view.trajectory)
    scene.trajectory.push_back(p.pose.translation());
  for (const auto& [k, t] : view.session_trajectories) {
    gltf::SceneTrajectory& s = scene.session_trajectories.emplace_back();
    s.session = k;
    for (const trajectory::StampedPose& p : t) s.points.push_back(p.pose.translation());
  }
  scene.loop_closures = view.loop_closures;
  if (view.changes) {
    const grid::GridGeometry& g = view.changes->geometry;
    for (size_t i = 0; i < view.changes->regions.size(); ++i) {
      const changes::Region& r = view.changes->regions[i];
      gltf::SceneChange c;
      c.id = static_cast<int>(i) + 1;
      c.appeared = r.kind == changes::Kind::kAppeared;
      c.from_session = r.from_session;
      c.to_session = r.to_session;
      c.area_m2 = r.area_m2;
      for (const changes::CellRun& run : r.runs) {
        c.rectangles.emplace_back(
            g.origin_m + g.resolution_m * Eigen::Vector2d(run.x_begin, run.y),
            g.origin_m + g.resolution_m * Eigen::Vector2d(run.x_end, run.y + 1));
      }
      scene.changes.push_back(std::move(c));
    }
  }
  scene.asset_extras["producer"] = std::string("strata-bundle ") + strata::kVersion;
  if (!metrics.empty()) scene.asset_extras["metrics"] = metrics;
  return scene;
}

// Pixel geometry shared by the two preview panels: the grid's extent (or the data's, without
// a grid), scaled up so that small maps stay legible.
struct Canvas {
  double resolution_m;
  Eigen::Vector2d origin_m;
  int width, height;
  int scale;
  cv::Point ToPixel(const Eigen::Vector2d& p) const {
    const double u = (p.x() - origin_m.x()) / resolution_m * scale;
    const double v = height * scale - (p.y() - origin_m.y()) / resolution_m * scale;
    return {static_cast<int>(std::lround(u)), static_cast<int>(std::lround(v))};
  }
};

Canvas CanvasOf(const LayersView& view) {
  Canvas c{0.05, Eigen::Vector2d::Zero(), 1, 1, 1};
  if (view.grid) {
    c.resolution_m = view.grid->resolution_m;
    c.origin_m = view.grid->origin_m;
    c.width = view.grid->width;
    c.height = view.grid->height;
  } else {
    Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
    auto grow = [&](double x, double y) {
      lo = lo.cwiseMin(Eigen::Vector2d(x, y));
      hi = hi.cwiseMax(Eigen::Vector2d(x, y));
    };
    for (const ViewPoint& p : view.points) grow(p.p.x(), p.p.y());
    for (const auto& p : view.trajectory) grow(p.pose.translation().x(), p.pose.translation().y());
    for (const auto& [k, t] : view.session_trajectories) {
      for (const auto& p : t) grow(p.pose.translation().x(), p.pose.translation().y());
    }
    if (lo.x() > hi.x()) lo = hi = Eigen::Vector2d::Zero();
    c.origin_m = lo - Eigen::Vector2d(1, 1);
    c.width = std::max(1, static_cast<int>(std::ceil((hi.x() - lo.x() + 2) / c.resolution_m)));
    c.height = std::max(1, static_cast<int>(std::ceil((hi.y() - lo.y() + 2) / c.resolution_m)));
  }
  c.scale = std::clamp(1000 / std::max(c.width, c.height), 1, 8);
  return c;
}

cv::Mat GridPanel(const LayersView& view, const Canvas& c) {
  cv::Mat panel(c.height, c.width, CV_8UC3, cv::Scalar(205, 205, 205));
  if (view.grid) {
    for (int y = 0; y < c.height; ++y) {
      for (int x = 0; x < c.width; ++x) {
        const uint8_t v = grid::TrinaryPixel(view.grid->at(x, y));
        panel.at<cv::Vec3b>(c.height - 1 - y, x) = cv::Vec3b(v, v, v);
      }
    }
  }
  cv::resize(panel, panel, cv::Size(c.width * c.scale, c.height * c.scale), 0, 0,
             cv::INTER_NEAREST);
  // The change regions' cells in the scene's colours (orange appeared, violet disappeared).
  if (view.changes) {
    const grid::GridGeometry& g = view.changes->geometry;
    for (const changes::Region& r : view.changes->regions) {
      const gltf::Rgb8 colour =
          r.kind == changes::Kind::kAppeared ? gltf::kAppearedColour : gltf::kDisappearedColour;
      for (const changes::CellRun& run : r.runs) {
        const cv::Point a =
            c.ToPixel(g.origin_m + g.resolution_m * Eigen::Vector2d(run.x_begin, run.y + 1));
        const cv::Point b =
            c.ToPixel(g.origin_m + g.resolution_m * Eigen::Vector2d(run.x_end, run.y));
        cv::rectangle(panel, a, b - cv::Point(1, 1), cv::Scalar(colour.b, colour.g, colour.r),
                      cv::FILLED);
      }
    }
  }
  for (const auto& [a, b] : view.loop_closures) {
    cv::line(panel, c.ToPixel(a.head<2>()), c.ToPixel(b.head<2>()), cv::Scalar(0, 212, 255), 1,
             cv::LINE_AA);
  }
  std::vector<cv::Point> line;
  for (const auto& p : view.trajectory) line.push_back(c.ToPixel(p.pose.translation().head<2>()));
  if (line.size() >= 2) cv::polylines(panel, line, false, cv::Scalar(255, 101, 21), 2, cv::LINE_AA);
  // Later sessions' trajectories in the scene's colours.
  for (const auto& [k, t] : view.session_trajectories) {
    std::vector<cv::Point> session_line;
    for (const auto& p : t) session_line.push_back(c.ToPixel(p.pose.translation().head<2>()));
    const gltf::Rgb8 colour = gltf::SessionTrajectoryColour(k);
    if (session_line.size() >= 2) {
      cv::polylines(panel, session_line, false, cv::Scalar(colour.b, colour.g, colour.r), 2,
                    cv::LINE_AA);
    }
  }
  for (const markers::Marker& m : view.markers.markers) {
    const cv::Point p = c.ToPixel(m.position.head<2>());
    cv::circle(panel, p, 6, cv::Scalar(200, 0, 255), cv::FILLED, cv::LINE_AA);
    cv::putText(panel, m.name, p + cv::Point(9, -6), cv::FONT_HERSHEY_SIMPLEX, 0.5,
                cv::Scalar(255, 255, 255), 3, cv::LINE_AA);
    cv::putText(panel, m.name, p + cv::Point(9, -6), cv::FONT_HERSHEY_SIMPLEX, 0.5,
                cv::Scalar(120, 0, 150), 1, cv::LINE_AA);
  }
  return panel;
}

// Top-down rendering of the cloud: per pixel, the colour of the highest point.
cv::Mat CloudPanel(const LayersView& view, const Canvas& c) {
  const int w = c.width * c.scale, h = c.height * c.scale;
  cv::Mat panel(h, w, CV_8UC3, cv::Scalar(40, 40, 40));
  cv::Mat top(h, w, CV_32F, cv::Scalar(-1e30f));
  for (const ViewPoint& p : view.points) {
    const cv::Point px = c.ToPixel(Eigen::Vector2d(p.p.x(), p.p.y()));
    for (int dy = 0; dy < c.scale; ++dy) {
      for (int dx = 0; dx < c.scale; ++dx) {
        const int u = px.x + dx, v = px.y + dy;
        if (u < 0 || v < 0 || u >= w || v >= h || top.at<float>(v, u) >= p.p.z()) continue;
        top.at<float>(v, u) = p.p.z();
        panel.at<cv::Vec3b>(v, u) = cv::Vec3b(p.b, p.g, p.r);
      }
    }
  }
  return panel;
}

}  // namespace

std::vector<DerivedFile> WriteDerivedFiles(const LayersView& view, const Options& options,
                                           const Json& metrics, const fs::path& dir) {
  std::vector<DerivedFile> written;
  gltf::GlbOptions glb;
  glb.max_scene_points = options.max_scene_points;
  glb.generator = std::string("strata-bundle ") + strata::kVersion;
  gltf::WriteGlb(dir / "map.glb", SceneOf(view, metrics), glb);
  written.push_back({"scene", "map.glb", "glTF 2.0 binary",
                     "all layers in one scene (grid, cloud, markers, trajectory, loop closures)",
                     "gltf"});

  const Canvas canvas = CanvasOf(view);
  cv::Mat preview = GridPanel(view, canvas);
  if (!view.points.empty()) cv::hconcat(preview, CloudPanel(view, canvas), preview);
  std::vector<uint8_t> png;
  if (!cv::imencode(".png", preview, png)) throw Error("cannot encode preview.png");
  WriteFileAtomic(dir / "preview.png",
                  std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
  written.push_back({"preview", "preview.png", "PNG",
                     "grid with trajectory, loop closures and markers; top-down cloud", "map"});
  return written;
}

}  // namespace strata::bundle
