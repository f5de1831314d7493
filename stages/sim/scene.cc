#include "stages/sim/scene.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include "common/parallel.h"

namespace strata::sim {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// One straight wall segment from a to b, less the door gaps on it, as prisms; the end pieces at
// polyline vertices reach half a thickness further so that corners close.
void AddWallSegment(const World& world, const Wall& wall, const Eigen::Vector2d& a,
                    const Eigen::Vector2d& b, double arc_offset_m, int texture,
                    std::vector<Prism>* out) {
  const Eigen::Vector2d ab = b - a;
  const double length = ab.norm();
  const Eigen::Vector2d dir = ab / length;
  const Eigen::Vector2d normal(-dir.y(), dir.x());
  const double half_t = 0.5 * wall.thickness_m;
  // Intervals along the segment, in metres from a.
  std::vector<std::pair<double, double>> gaps;
  std::vector<double> lintel_heights;
  for (const Door& door : world.doors) {
    const Eigen::Vector2d rel = door.center - a;
    const double s = rel.dot(dir), d = std::abs(rel.dot(normal));
    if (d > half_t + 0.05 || s < -0.01 || s > length + 0.01) continue;
    gaps.emplace_back(s - 0.5 * door.width_m, s + 0.5 * door.width_m);
    lintel_heights.push_back(door.height_m);
  }
  std::vector<size_t> order(gaps.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t i, size_t j) { return gaps[i] < gaps[j]; });
  auto piece = [&](double s0, double s1, double z0, double z1) {
    if (s1 - s0 < 1e-4 || z1 - z0 < 1e-4) return;
    Prism p;
    const Eigen::Vector2d c = a + dir * (0.5 * (s0 + s1));
    p.cx = c.x(), p.cy = c.y();
    p.cos_yaw = dir.x(), p.sin_yaw = dir.y();
    p.hx = 0.5 * (s1 - s0), p.hy = half_t;
    p.z0 = z0, p.z1 = z1;
    p.texture = texture;
    p.u_offset_m = arc_offset_m + s0;
    p.kind = SolidKind::kWall;
    out->push_back(p);
  };
  double s = -half_t;
  for (size_t k : order) {
    piece(s, std::max(s, gaps[k].first), 0.0, wall.height_m);
    piece(std::max(s, gaps[k].first), gaps[k].second, lintel_heights[k], wall.height_m);
    s = std::max(s, gaps[k].second);
  }
  piece(s, length + half_t, 0.0, wall.height_m);
}

}  // namespace

Scene::Scene(const World& world, double cell_m, int threads) : cell_m_(cell_m) {
  // The textures first, each with its mip pyramid, drawn on every thread: the surfaces' in the
  // order of their names, then the objects' faces.
  std::vector<std::function<Texture()>> draw;
  std::map<std::string, int> texture_index;
  for (const auto& [name, spec] : world.textures) {
    texture_index[name] = static_cast<int>(draw.size());
    draw.push_back([&spec = spec, &name = name] {
      return Texture(DrawSurfaceTexture(spec, NameSeed("texture:" + name)), spec.texels_per_m,
                     false);
    });
  }
  for (const Object& o : world.objects) {
    object_textures_.push_back(static_cast<int>(draw.size()));
    draw.push_back([&o] {
      const cv::Size size = ObjectTextureSize(o);
      return Texture(DrawObjectTexture(o, NameSeed("object:" + o.name), size.width, size.height),
                     size.width / o.size_m.y(), true);
    });
  }
  textures_.resize(draw.size());
  ParallelFor(draw.size(), threads, [&](size_t i) { textures_[i] = draw[i](); });
  floor_texture_ = texture_index.at(world.floor_texture);
  ceiling_m_ = world.ceiling_height_m;
  if (!world.ceiling_texture.empty()) ceiling_texture_ = texture_index.at(world.ceiling_texture);

  for (const Wall& wall : world.walls) {
    std::vector<Eigen::Vector2d> pts = wall.points;
    if (wall.closed) pts.push_back(pts.front());
    double arc = 0.0;
    for (size_t i = 1; i < pts.size(); ++i) {
      AddWallSegment(world, wall, pts[i - 1], pts[i], arc, texture_index.at(wall.texture),
                     &prisms_);
      arc += (pts[i] - pts[i - 1]).norm();
    }
  }
  for (const Furniture& f : world.furniture) {
    Prism p;
    p.cos_yaw = std::cos(f.yaw_rad), p.sin_yaw = std::sin(f.yaw_rad);
    p.texture = texture_index.at(f.texture);
    p.kind = SolidKind::kFurniture;
    p.u_offset_m = std::fmod(std::abs(f.center.x() * 1.7 + f.center.y() * 2.3), 3.0);
    if (f.type == "box") {
      p.cx = f.center.x(), p.cy = f.center.y();
      p.hx = 0.5 * f.size_m.x(), p.hy = 0.5 * f.size_m.y();
      p.z0 = 0.0, p.z1 = f.size_m.z();
      prisms_.push_back(p);
      continue;
    }
    // Table: the top, then four legs inset by half a leg width.
    Prism top = p;
    top.cx = f.center.x(), top.cy = f.center.y();
    top.hx = 0.5 * f.size_m.x(), top.hy = 0.5 * f.size_m.y();
    top.z0 = f.size_m.z() - f.top_thickness_m, top.z1 = f.size_m.z();
    prisms_.push_back(top);
    for (int sx : {-1, 1}) {
      for (int sy : {-1, 1}) {
        Prism leg = p;
        const double lx = sx * (top.hx - f.leg_width_m), ly = sy * (top.hy - f.leg_width_m);
        leg.cx = f.center.x() + p.cos_yaw * lx - p.sin_yaw * ly;
        leg.cy = f.center.y() + p.sin_yaw * lx + p.cos_yaw * ly;
        leg.hx = leg.hy = 0.5 * f.leg_width_m;
        leg.z0 = 0.0, leg.z1 = top.z0;
        prisms_.push_back(leg);
      }
    }
  }
  for (size_t i = 0; i < world.objects.size(); ++i) {
    const Object& o = world.objects[i];
    Prism p;
    p.cx = o.center.x(), p.cy = o.center.y();
    p.cos_yaw = std::cos(o.yaw_rad), p.sin_yaw = std::sin(o.yaw_rad);
    p.hx = 0.5 * o.size_m.x(), p.hy = 0.5 * o.size_m.y();
    p.z0 = o.base_z_m, p.z1 = o.base_z_m + o.size_m.z();
    p.texture = object_textures_[i];
    p.kind = SolidKind::kObject;
    p.object = static_cast<int>(i);
    prisms_.push_back(p);
  }

  for (Prism& p : prisms_) {
    if (p.cos_yaw == 1.0 && p.sin_yaw == 0.0) p.axes = Prism::kAlongX;
    if (p.cos_yaw == -1.0 && p.sin_yaw == 0.0) p.axes = Prism::kAgainstX;
    if (p.cos_yaw == 0.0 && p.sin_yaw == 1.0) p.axes = Prism::kAlongY;
    if (p.cos_yaw == 0.0 && p.sin_yaw == -1.0) p.axes = Prism::kAgainstY;
  }

  // The acceleration grid over the floor plan.
  min_ = Eigen::Vector2d::Constant(kInf), max_ = Eigen::Vector2d::Constant(-kInf);
  std::vector<Eigen::Vector4d> boxes;  // axis-aligned footprint of each prism
  for (const Prism& p : prisms_) {
    const double ex = std::abs(p.cos_yaw) * p.hx + std::abs(p.sin_yaw) * p.hy;
    const double ey = std::abs(p.sin_yaw) * p.hx + std::abs(p.cos_yaw) * p.hy;
    boxes.emplace_back(p.cx - ex, p.cy - ey, p.cx + ex, p.cy + ey);
    min_ = min_.cwiseMin(Eigen::Vector2d(p.cx - ex, p.cy - ey));
    max_ = max_.cwiseMax(Eigen::Vector2d(p.cx + ex, p.cy + ey));
  }
  if (prisms_.empty()) min_ = max_ = Eigen::Vector2d::Zero();
  min_ -= Eigen::Vector2d::Constant(cell_m_);
  max_ += Eigen::Vector2d::Constant(cell_m_);
  nx_ = std::max(1, static_cast<int>(std::ceil((max_.x() - min_.x()) / cell_m_)));
  ny_ = std::max(1, static_cast<int>(std::ceil((max_.y() - min_.y()) / cell_m_)));
  std::vector<std::vector<uint32_t>> cells(static_cast<size_t>(nx_) * ny_);
  for (size_t i = 0; i < boxes.size(); ++i) {
    const auto& b = boxes[i];
    const int x0 = std::clamp(static_cast<int>((b[0] - min_.x()) / cell_m_), 0, nx_ - 1);
    const int y0 = std::clamp(static_cast<int>((b[1] - min_.y()) / cell_m_), 0, ny_ - 1);
    const int x1 = std::clamp(static_cast<int>((b[2] - min_.x()) / cell_m_), 0, nx_ - 1);
    const int y1 = std::clamp(static_cast<int>((b[3] - min_.y()) / cell_m_), 0, ny_ - 1);
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) cells[static_cast<size_t>(y) * nx_ + x].push_back(i);
    }
  }
  cell_start_.push_back(0);
  for (const auto& c : cells) {
    cell_items_.insert(cell_items_.end(), c.begin(), c.end());
    cell_start_.push_back(static_cast<uint32_t>(cell_items_.size()));
  }
}

bool Scene::Occupied(double x, double y, double z_lo, double z_hi) const {
  const int ix = static_cast<int>(std::floor((x - min_.x()) / cell_m_));
  const int iy = static_cast<int>(std::floor((y - min_.y()) / cell_m_));
  if (ix < 0 || iy < 0 || ix >= nx_ || iy >= ny_) return false;
  const size_t cell = static_cast<size_t>(iy) * nx_ + ix;
  for (uint32_t k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) {
    const Prism& p = prisms_[cell_items_[k]];
    if (p.z1 < z_lo || p.z0 > z_hi) continue;
    const double rx = x - p.cx, ry = y - p.cy;
    const double lx = p.cos_yaw * rx + p.sin_yaw * ry, ly = -p.sin_yaw * rx + p.cos_yaw * ry;
    if (std::abs(lx) <= p.hx && std::abs(ly) <= p.hy) return true;
  }
  return false;
}

}  // namespace strata::sim
