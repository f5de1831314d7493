#pragma once
// The world as ray-castable geometry: every solid is a vertical prism (an oriented rectangle in
// the floor plan times a height interval): wall pieces, lintels, furniture, table legs and tops,
// objects. The floor (z = 0) and the ceiling are planes. A uniform 2D grid over the floor plan
// lists the prisms that touch each cell; a ray walks the cells of its floor-plan projection
// (Amanatides & Woo) and stops at the first cell whose exit lies beyond the nearest hit.
// Cast and Shade are defined here, inline: they run once per pixel, and the camera model calls
// them from another file.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "stages/sim/texture.h"
#include "stages/sim/world.h"

namespace strata::sim {

enum class SolidKind : uint8_t { kWall, kFurniture, kObject };

struct Prism {
  double cx = 0, cy = 0;  // centre in the floor plan
  double cos_yaw = 1, sin_yaw = 0;
  double hx = 0, hy = 0;  // half extents along the prism's own x and y
  double z0 = 0, z1 = 0;  // height interval
  int texture = 0;        // index into Scene::textures()
  double u_offset_m = 0;  // shifts tiled textures so neighbouring pieces differ
  SolidKind kind = SolidKind::kWall;
  int object = -1;  // index into World::objects for objects
  // kAxisAligned*: (cos_yaw, sin_yaw) is exactly (1, 0), (-1, 0), (0, 1) or (0, -1), so the
  // ray's direction in the prism's frame is the world direction's components, negated or
  // swapped, bit for bit: the slab tests take the ray's own reciprocals (no division).
  enum Axes : uint8_t { kRotated, kAlongX, kAgainstX, kAlongY, kAgainstY };
  Axes axes = kRotated;
};

struct Hit {
  double t = std::numeric_limits<double>::infinity();  // ray parameter (origin + t * dir)
  int prism = -1;                                      // -1 floor, -2 ceiling, -3 nothing
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  double u = 0, v = 0;  // surface coordinates: metres, or 0..1 on stretched faces
  double face_w_m = 1;  // width of the face hit (stretched textures)
  int texture = -1;
  bool hit() const { return prism != -3; }
};

class Scene {
 public:
  static constexpr double kCellM = 0.5;  // the floor-plan grid's cell
  // The textures are drawn on `threads` threads (the same bytes for any count).
  explicit Scene(const World& world, double cell_m = kCellM, int threads = 1);

  // What every ray from one point shares (a camera frame's or a laser scan's rays): the point,
  // its cell of the floor-plan grid and that cell's boundaries, the point in each prism's frame.
  struct Origin {
    Eigen::Vector3d o;
    int ix = 0, iy = 0;
    bool inside = false;  // the point lies in the grid
    // A cell boundary less the point: [0] for a ray going to -x (-y), [1] to +x (+y).
    double boundary_x[2] = {0, 0}, boundary_y[2] = {0, 0};
    std::vector<double> local;  // x, y of the point in each prism's frame
  };
  Origin RaysFrom(const Eigen::Vector3d& origin) const;
  // Nearest surface along origin + t * dir for t in (0, t_max]; dir need not be unit length
  // (a camera passes z = 1 rays so that t is the depth).
  Hit Cast(const Origin& origin, const Eigen::Vector3d& dir, double t_max) const;
  Hit Cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_max) const;
  // Colour of a hit (BGR, 0..255 floats) for a pixel footprint of `footprint_m` metres, for a
  // ray of direction `dir` and length `dir_norm` = |dir|.
  void Shade(const Hit& hit, const Eigen::Vector3d& dir, double dir_norm, double footprint_m,
             float bgr[3]) const;

  const std::vector<Prism>& prisms() const { return prisms_; }
  const std::vector<Texture>& textures() const { return textures_; }
  // Index of an object's texture (its face image) in textures().
  int object_texture(int object) const { return object_textures_[object]; }
  // True when the floor-plan point lies inside a prism whose height interval overlaps [z_lo, z_hi].
  bool Occupied(double x, double y, double z_lo, double z_hi) const;
  Eigen::Vector2d min_corner() const { return min_; }
  Eigen::Vector2d max_corner() const { return max_; }

 private:
  // The reciprocals of a ray's direction components (where they are not about 0), shared by
  // every prism test of the ray.
  struct Reciprocals {
    double x = 0, y = 0, z = 0;
  };
  // (lx, ly): the ray's origin in the prism's frame; oz its height.
  bool IntersectPrism(const Prism& p, double lx, double ly, double oz, const Eigen::Vector3d& d,
                      const Reciprocals& inv, double t_best, Hit* hit) const;

  std::vector<Prism> prisms_;
  std::vector<Texture> textures_;
  std::vector<int> object_textures_;
  int floor_texture_ = 0, ceiling_texture_ = -1;
  double ceiling_m_ = 0;
  Eigen::Vector2d min_, max_;
  double cell_m_;
  int nx_ = 0, ny_ = 0;
  std::vector<uint32_t> cell_start_;  // CSR layout: cell i holds cell_items_[start[i], start[i+1])
  std::vector<uint32_t> cell_items_;
};

// Inline definitions (see the top of the file).

inline Scene::Origin Scene::RaysFrom(const Eigen::Vector3d& o) const {
  Origin origin;
  origin.o = o;
  const double gx = (o.x() - min_.x()) / cell_m_, gy = (o.y() - min_.y()) / cell_m_;
  origin.ix = static_cast<int>(std::floor(gx)), origin.iy = static_cast<int>(std::floor(gy));
  origin.inside = origin.ix >= 0 && origin.iy >= 0 && origin.ix < nx_ && origin.iy < ny_;
  for (int positive = 0; positive < 2; ++positive) {
    origin.boundary_x[positive] = (origin.ix + positive) * cell_m_ + min_.x() - o.x();
    origin.boundary_y[positive] = (origin.iy + positive) * cell_m_ + min_.y() - o.y();
  }
  origin.local.resize(2 * prisms_.size());
  for (size_t i = 0; i < prisms_.size(); ++i) {
    const Prism& p = prisms_[i];
    const double rx = o.x() - p.cx, ry = o.y() - p.cy;
    origin.local[2 * i] = p.cos_yaw * rx + p.sin_yaw * ry;
    origin.local[2 * i + 1] = -p.sin_yaw * rx + p.cos_yaw * ry;
  }
  return origin;
}

inline bool Scene::IntersectPrism(const Prism& p, double lx, double ly, double oz,
                                  const Eigen::Vector3d& d, const Reciprocals& inv_d, double t_best,
                                  Hit* hit) const {
  // The direction in the prism's frame and its reciprocals: for an axis-aligned prism the
  // world components themselves (the rotation's products by exact 0 and 1 change no bit).
  double dx, dy, inv_x, inv_y;
  switch (p.axes) {
    case Prism::kAlongX:
      dx = d.x(), dy = d.y(), inv_x = inv_d.x, inv_y = inv_d.y;
      break;
    case Prism::kAgainstX:
      dx = -d.x(), dy = -d.y(), inv_x = -inv_d.x, inv_y = -inv_d.y;
      break;
    case Prism::kAlongY:
      dx = d.y(), dy = -d.x(), inv_x = inv_d.y, inv_y = -inv_d.x;
      break;
    case Prism::kAgainstY:
      dx = -d.y(), dy = d.x(), inv_x = -inv_d.y, inv_y = inv_d.x;
      break;
    default:
      dx = p.cos_yaw * d.x() + p.sin_yaw * d.y();
      dy = -p.sin_yaw * d.x() + p.cos_yaw * d.y();
      inv_x = std::abs(dx) < 1e-12 ? 0.0 : 1.0 / dx;
      inv_y = std::abs(dy) < 1e-12 ? 0.0 : 1.0 / dy;
  }
  double t0 = 0.0, t1 = t_best;
  int axis = -1;
  double sign = 0;
  // `inv` is 1 / dir (only read when |dir| >= 1e-12).
  auto slab = [&](double origin, double dir, double inv, double lo, double hi, int a) {
    if (std::abs(dir) < 1e-12) return origin >= lo && origin <= hi;
    double ta = (lo - origin) * inv, tb = (hi - origin) * inv;
    if (ta > tb) std::swap(ta, tb);
    if (ta > t0) t0 = ta, axis = a, sign = dir > 0 ? -1.0 : 1.0;
    t1 = std::min(t1, tb);
    return t0 <= t1;
  };
  if (!slab(lx, dx, inv_x, -p.hx, p.hx, 0) || !slab(ly, dy, inv_y, -p.hy, p.hy, 1) ||
      !slab(oz, d.z(), inv_d.z, p.z0, p.z1, 2)) {
    return false;
  }
  if (axis < 0 || t0 >= t_best) return false;  // origin inside the prism, or farther than best
  const double px = lx + t0 * dx, py = ly + t0 * dy, pz = oz + t0 * d.z();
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

inline Hit Scene::Cast(const Origin& origin, const Eigen::Vector3d& d, double t_max) const {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const Eigen::Vector3d& o = origin.o;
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
  Reciprocals inv;
  if (std::abs(d.x()) >= 1e-12) inv.x = 1.0 / d.x();
  if (std::abs(d.y()) >= 1e-12) inv.y = 1.0 / d.y();
  if (std::abs(d.z()) >= 1e-12) inv.z = 1.0 / d.z();
  const Prism* prisms = prisms_.data();
  const double* local = origin.local.data();
  auto test = [&](uint32_t i) {
    if (IntersectPrism(prisms[i], local[2 * i], local[2 * i + 1], o.z(), d, inv, best.t, &best)) {
      best.prism = static_cast<int>(i);
    }
  };
  if (!origin.inside) {
    for (uint32_t i = 0; i < prisms_.size(); ++i) test(i);
  } else {
    int ix = origin.ix, iy = origin.iy;
    const double dx = d.x(), dy = d.y();
    const int step_x = dx > 0 ? 1 : -1, step_y = dy > 0 ? 1 : -1;
    double next_x = kInf, next_y = kInf, delta_x = kInf, delta_y = kInf;
    if (std::abs(dx) > 1e-15) {
      next_x = origin.boundary_x[dx > 0 ? 1 : 0] / dx;
      delta_x = cell_m_ / std::abs(dx);
    }
    if (std::abs(dy) > 1e-15) {
      next_y = origin.boundary_y[dy > 0 ? 1 : 0] / dy;
      delta_y = cell_m_ / std::abs(dy);
    }
    const uint32_t* cell_start = cell_start_.data();
    const uint32_t* cell_items = cell_items_.data();
    while (true) {
      const size_t cell = static_cast<size_t>(iy) * nx_ + ix;
      for (uint32_t k = cell_start[cell]; k < cell_start[cell + 1]; ++k) test(cell_items[k]);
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

inline Hit Scene::Cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_max) const {
  return Cast(RaysFrom(o), d, t_max);
}

inline void Scene::Shade(const Hit& hit, const Eigen::Vector3d& dir, double dir_norm,
                         double footprint_m, float bgr[3]) const {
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

}  // namespace strata::sim
