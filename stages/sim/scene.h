#pragma once
// The world as ray-castable geometry: every solid is a vertical prism (an oriented rectangle in
// the floor plan times a height interval): wall pieces, lintels, furniture, table legs and tops,
// objects. The floor (z = 0) and the ceiling are planes. A uniform 2D grid over the floor plan
// lists the prisms that touch each cell; a ray walks the cells of its floor-plan projection
// (Amanatides & Woo) and stops at the first cell whose exit lies beyond the nearest hit.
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
  explicit Scene(const World& world, double cell_m = 0.5);

  // Nearest surface along origin + t * dir for t in (0, t_max]; dir need not be unit length
  // (a camera passes z = 1 rays so that t is the depth).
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
  bool IntersectPrism(const Prism& p, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                      double t_best, Hit* hit) const;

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

}  // namespace strata::sim
