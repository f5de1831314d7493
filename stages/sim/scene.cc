#include "stages/sim/scene.h"

#include <algorithm>
#include <cmath>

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

Scene::Scene(const World& world, double cell_m) : cell_m_(cell_m) {
  std::map<std::string, int> texture_index;
  for (const auto& [name, spec] : world.textures) {
    texture_index[name] = static_cast<int>(textures_.size());
    textures_.emplace_back(DrawSurfaceTexture(spec, NameSeed("texture:" + name)), spec.texels_per_m,
                           false);
  }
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
    const cv::Size size = ObjectTextureSize(o);
    object_textures_.push_back(static_cast<int>(textures_.size()));
    textures_.emplace_back(
        DrawObjectTexture(o, NameSeed("object:" + o.name), size.width, size.height),
        size.width / o.size_m.y(), true);
    Prism p;
    p.cx = o.center.x(), p.cy = o.center.y();
    p.cos_yaw = std::cos(o.yaw_rad), p.sin_yaw = std::sin(o.yaw_rad);
    p.hx = 0.5 * o.size_m.x(), p.hy = 0.5 * o.size_m.y();
    p.z0 = o.base_z_m, p.z1 = o.base_z_m + o.size_m.z();
    p.texture = object_textures_.back();
    p.kind = SolidKind::kObject;
    p.object = static_cast<int>(i);
    prisms_.push_back(p);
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

bool Scene::IntersectPrism(const Prism& p, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                           double t_best, Hit* hit) const {
  const double rx = o.x() - p.cx, ry = o.y() - p.cy;
  const double lx = p.cos_yaw * rx + p.sin_yaw * ry, ly = -p.sin_yaw * rx + p.cos_yaw * ry;
  const double dx = p.cos_yaw * d.x() + p.sin_yaw * d.y();
  const double dy = -p.sin_yaw * d.x() + p.cos_yaw * d.y();
  double t0 = 0.0, t1 = t_best;
  int axis = -1;
  double sign = 0;
  auto slab = [&](double origin, double dir, double lo, double hi, int a) {
    if (std::abs(dir) < 1e-12) return origin >= lo && origin <= hi;
    const double inv = 1.0 / dir;
    double ta = (lo - origin) * inv, tb = (hi - origin) * inv;
    if (ta > tb) std::swap(ta, tb);
    if (ta > t0) t0 = ta, axis = a, sign = dir > 0 ? -1.0 : 1.0;
    t1 = std::min(t1, tb);
    return t0 <= t1;
  };
  if (!slab(lx, dx, -p.hx, p.hx, 0) || !slab(ly, dy, -p.hy, p.hy, 1) ||
      !slab(o.z(), d.z(), p.z0, p.z1, 2)) {
    return false;
  }
  if (axis < 0 || t0 >= t_best) return false;  // origin inside the prism, or farther than best
  const double px = lx + t0 * dx, py = ly + t0 * dy, pz = o.z() + t0 * d.z();
  double u, v, w, h;
  if (axis == 0) {
    hit->normal = {p.cos_yaw * sign, p.sin_yaw * sign, 0};
    u = sign > 0 ? py + p.hy : p.hy - py;
    v = pz - p.z0, w = 2 * p.hy, h = p.z1 - p.z0;
  } else if (axis == 1) {
    hit->normal = {-p.sin_yaw * sign, p.cos_yaw * sign, 0};
    u = sign > 0 ? p.hx - px : px + p.hx;
    v = pz - p.z0, w = 2 * p.hx, h = p.z1 - p.z0;
  } else {
    hit->normal = {0, 0, sign};
    u = px + p.hx, v = py + p.hy, w = 2 * p.hx, h = 2 * p.hy;
  }
  const Texture& tex = textures_[p.texture];
  if (tex.stretched()) {
    hit->u = u / w, hit->v = v / h;
  } else {
    hit->u = u + p.u_offset_m, hit->v = v;
  }
  hit->face_w_m = w;
  hit->t = t0;
  hit->texture = p.texture;
  return true;
}

Hit Scene::Cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_max) const {
  Hit best;
  best.prism = -3;
  best.t = t_max;
  if (d.z() < 0 && o.z() > 0) {
    const double t = -o.z() / d.z();
    if (t < best.t) {
      best.t = t, best.prism = -1, best.normal = {0, 0, 1}, best.texture = floor_texture_;
    }
  } else if (d.z() > 0 && ceiling_m_ > 0 && o.z() < ceiling_m_) {
    const double t = (ceiling_m_ - o.z()) / d.z();
    if (t < best.t) {
      best.t = t, best.prism = -2, best.normal = {0, 0, -1}, best.texture = ceiling_texture_;
    }
  }
  const double t_end = best.t;
  auto test = [&](uint32_t i) {
    if (IntersectPrism(prisms_[i], o, d, best.t, &best)) best.prism = static_cast<int>(i);
  };
  const double gx = (o.x() - min_.x()) / cell_m_, gy = (o.y() - min_.y()) / cell_m_;
  int ix = static_cast<int>(std::floor(gx)), iy = static_cast<int>(std::floor(gy));
  if (ix < 0 || iy < 0 || ix >= nx_ || iy >= ny_) {
    for (uint32_t i = 0; i < prisms_.size(); ++i) test(i);
  } else {
    const double dx = d.x(), dy = d.y();
    const int step_x = dx > 0 ? 1 : -1, step_y = dy > 0 ? 1 : -1;
    double next_x = kInf, next_y = kInf, delta_x = kInf, delta_y = kInf;
    if (std::abs(dx) > 1e-15) {
      next_x = ((ix + (dx > 0 ? 1 : 0)) * cell_m_ + min_.x() - o.x()) / dx;
      delta_x = cell_m_ / std::abs(dx);
    }
    if (std::abs(dy) > 1e-15) {
      next_y = ((iy + (dy > 0 ? 1 : 0)) * cell_m_ + min_.y() - o.y()) / dy;
      delta_y = cell_m_ / std::abs(dy);
    }
    while (true) {
      const size_t cell = static_cast<size_t>(iy) * nx_ + ix;
      for (uint32_t k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) test(cell_items_[k]);
      const double t_exit = std::min(next_x, next_y);
      if (best.t <= t_exit || t_exit > t_end) break;
      if (next_x < next_y) {
        ix += step_x, next_x += delta_x;
        if (ix < 0 || ix >= nx_) break;
      } else {
        iy += step_y, next_y += delta_y;
        if (iy < 0 || iy >= ny_) break;
      }
    }
  }
  if (best.prism == -1 || best.prism == -2) {
    const Eigen::Vector3d p = o + best.t * d;
    best.u = p.x(), best.v = p.y(), best.face_w_m = 1.0;
  }
  if (best.prism == -3) best.t = kInf;
  return best;
}

void Scene::Shade(const Hit& hit, const Eigen::Vector3d& dir, double dir_norm, double footprint_m,
                  float bgr[3]) const {
  if (!hit.hit() || hit.texture < 0) {
    bgr[0] = bgr[1] = bgr[2] = 0.0f;
    return;
  }
  const Texture& tex = textures_[hit.texture];
  const double cos_inc = std::abs(hit.normal.dot(dir)) / dir_norm;
  double col, row, footprint;
  if (tex.stretched()) {
    const double tpm = tex.image().cols / hit.face_w_m;
    col = hit.u * tex.image().cols, row = (1.0 - hit.v) * tex.image().rows;
    footprint = footprint_m * tpm / std::sqrt(std::max(cos_inc, 0.05));
  } else {
    col = hit.u * tex.texels_per_m(), row = -hit.v * tex.texels_per_m();
    footprint = footprint_m * tex.texels_per_m() / std::sqrt(std::max(cos_inc, 0.05));
  }
  tex.Sample(col, row, footprint, bgr);
  // A fixed light from above and the side: faces of different orientation differ in brightness.
  static const Eigen::Vector3d kLight = Eigen::Vector3d(0.35, 0.25, 0.9).normalized();
  const float shade = static_cast<float>(0.62 + 0.38 * std::abs(hit.normal.dot(kLight)));
  for (int c = 0; c < 3; ++c) bgr[c] *= shade;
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
